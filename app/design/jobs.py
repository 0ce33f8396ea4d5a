"""Shaper designs for the live server, each in its own process with a time budget.

A design (SI's LPs, SMA's search, EI's convolutions) is pure Python and numpy that
would hold the GIL the 1 kHz physics thread and viser need, and one a thread could
never cancel. So the server runs each design in a child forked from a clean
forkserver (which has the design code imported already, so a child starts in
milliseconds), waits at most `budget_s`, and kills it past that. At most `workers`
designs run at once; one more is refused as busy rather than queued.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
from collections.abc import Callable

from pydantic import BaseModel

from app.design.service import DesignRequest, DesignResult, design
from shapers import ImpulseSequence

DESIGN_BUDGET_S = 10.0
DESIGN_WORKERS = 2


class DesignBudgetError(RuntimeError):
    """The design ran past its time budget and was cancelled."""


class DesignBusyError(RuntimeError):
    """Every design worker is busy."""


def _design_parts(payload: dict, plant_modes: list | None = None, curves: bool = False):
    """The design's parts; with `curves`, its to_dict too (curve, insensitivity, V at
    the plant modes), computed here rather than on the caller's GIL."""
    res = design(DesignRequest(**payload))
    parts = res.shaper.times.tolist(), res.shaper.amplitudes.tolist(), res.spec, res.extra
    return (*parts, res.to_dict(plant_modes) if curves else None)


def _child(fn: Callable, args: tuple, conn, nice: int = 0) -> None:
    try:
        if nice:
            os.nice(nice)
        conn.send(("ok", fn(*args)))
    except ValueError as exc:
        conn.send(("error", str(exc)))
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises it
        conn.send(("crash", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


_context_lock = threading.Lock()
_context = None


def _ctx():
    global _context
    with _context_lock:
        if _context is None:
            _context = mp.get_context("forkserver")
            # scipy.optimize and highspy too: shapers import them on first use (issue 34),
            # and a child importing them again for every SI or SMA design paid 0.3 s
            # (scipy) and 40 ms (highspy, SI's LP rounds) each time
            _context.set_forkserver_preload(
                ["app.design.child_blas", "app.design.service", "scipy.optimize", "highspy"]
            )
        return _context


class DesignRunner:
    """Designs (or any module-level function of picklable arguments) in a child process.
    Raises the function's ValueError, DesignBudgetError or DesignBusyError."""

    def __init__(
        self, budget_s: float = DESIGN_BUDGET_S, workers: int = DESIGN_WORKERS, nice: int = 0
    ) -> None:
        """nice: the children's niceness, for work nobody waits on (the server's mode
        maps): the live cranes' threads come first when the cores are busy."""
        self.budget_s = budget_s
        self.nice = nice
        self._slots = threading.BoundedSemaphore(workers)

    def run(self, req: BaseModel, wait: bool = False) -> DesignResult:
        """design(req), on the budget; `wait` for a free worker, or refuse."""
        times, amps, spec, extra, _ = self.call(_design_parts, req.model_dump(), wait=wait)
        return DesignResult(req, ImpulseSequence(times, amps), spec, extra)

    def run_dict(self, req: BaseModel, plant_modes: list[tuple[float, float]] | None = None,
                 wait: bool = False) -> tuple[DesignResult, dict]:  # fmt: skip
        """design(req) and its to_dict(plant_modes), both in the child: the curves and
        the insensitivity band cost the caller's process nothing (the Design tab's
        redraw, REST's design answers)."""
        times, amps, spec, extra, out = self.call(
            _design_parts, req.model_dump(), plant_modes, True, wait=wait
        )
        return DesignResult(req, ImpulseSequence(times, amps), spec, extra), out

    def call(self, fn: Callable, *args: object, wait: bool = False) -> object:
        """fn(*args) in a child, on the budget; `wait` for a free worker, or refuse."""
        if not self._slots.acquire(blocking=wait):
            raise DesignBusyError(f"{DESIGN_WORKERS} designs are running: try again shortly")
        try:
            return self._call(fn, args)
        finally:
            self._slots.release()

    def _call(self, fn: Callable, args: tuple) -> object:
        ctx = _ctx()
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_child, args=(fn, args, send, self.nice), daemon=True)
        proc.start()
        send.close()
        try:
            if not recv.poll(self.budget_s):
                raise DesignBudgetError(
                    f"the design ran past its {self.budget_s:g} s budget and was cancelled: "
                    "ask for fewer modes, ranges or a narrower band"
                )
            try:
                msg = recv.recv()
            except EOFError:
                raise RuntimeError("the design process died") from None
        finally:
            recv.close()
            if proc.is_alive():
                proc.kill()
            proc.join()
        if msg[0] == "error":
            raise ValueError(msg[1])
        if msg[0] == "crash":
            raise RuntimeError(msg[1])
        return msg[1]
