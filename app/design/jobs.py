"""Shaper designs for the live server, each in its own process with a time budget.

A design (SI's LPs, SMA's search, EI's convolutions) is pure Python and numpy that
would hold the GIL the 1 kHz physics thread and viser need, and one a thread could
never cancel. So the server runs each design in a child process started from a clean
forkserver (which has the design code imported already), waits at most `budget_s`,
and kills the child past that. At most `workers` designs run at once; one more is
refused as busy rather than queued.

The children stay up between designs, each waiting for its next call: a fresh fork per
design cost 30 ms of every redraw here (a ZV's 12 ms of work took 43 ms), in process
start-up and in the first touch of the memory it shares with the forkserver. A child
that overran its budget, crashed, or served RECYCLE_AFTER calls is replaced by a new
one, so no call can leave a broken or bloated process for the next.

A design is a pure function of its request (one BLAS thread, no clock, no randomness but
seeded starts), so `run_dict` keeps the last CACHE_SIZE answers, refusals included: a
type switched back to, or a value typed again, is answered at once and bit for bit.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import pickle
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable

from pydantic import BaseModel

from app.design.service import DesignRequest, DesignResult, design
from shapers import ImpulseSequence

DESIGN_BUDGET_S = 10.0
DESIGN_WORKERS = 2
RECYCLE_AFTER = 500  # calls a child serves before a fresh one takes over
CACHE_SIZE = 64  # designs run_dict keeps: 23 kB pickled at 601 points, 181 kB at the 5000 allowed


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


def _serve(jobs, results, nice: int = 0) -> None:
    """A child's life: each call that arrives, run and answered, until the pipe closes."""
    if nice:
        os.nice(nice)
    while True:
        try:
            fn, args = jobs.recv()
        except (EOFError, OSError):  # the runner closed it, or its process went
            return
        try:
            msg = ("ok", fn(*args))
        except ValueError as exc:
            msg = ("error", str(exc))
        except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises it
            msg = ("crash", f"{type(exc).__name__}: {exc}")
        try:
            results.send(msg)
        except Exception as exc:  # noqa: BLE001 - an answer that cannot be sent is a crash
            results.send(("crash", f"{type(exc).__name__}: {exc}"))


def _stop_all(children: list) -> None:
    while children:
        children.pop().stop()


class _Child:
    """One waiting child process and its two pipes."""

    def __init__(self, nice: int) -> None:
        ctx = _ctx()
        self._jobs_r, self.jobs = ctx.Pipe(duplex=False)
        self.results, self._results_w = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(target=_serve, args=(self._jobs_r, self._results_w, nice),
                                daemon=True)  # fmt: skip
        self.proc.start()
        self._jobs_r.close()  # the child's ends: a dead child then reads as EOF here
        self._results_w.close()
        self.calls = 0

    def stop(self) -> None:
        self.jobs.close()
        self.results.close()
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join()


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
        self._idle: list[_Child] = []  # children waiting for a call (at most `workers`)
        self._idle_lock = threading.Lock()
        self._running = 0  # calls in a child now
        self._cache: OrderedDict[tuple, bytes] = OrderedDict()  # request -> pickled answer
        self._cache_lock = threading.Lock()
        # a runner dropped without close() takes its waiting children with it
        self._finalizer = weakref.finalize(self, _stop_all, self._idle)

    def close(self) -> None:
        """Stop the waiting children (a call after this starts a new one)."""
        with self._idle_lock:
            _stop_all(self._idle)

    def run(self, req: BaseModel, wait: bool = False) -> DesignResult:
        """design(req), on the budget; `wait` for a free worker, or refuse."""
        times, amps, spec, extra, _ = self.call(_design_parts, req.model_dump(), wait=wait)
        return DesignResult(req, ImpulseSequence(times, amps), spec, extra)

    def run_dict(self, req: BaseModel, plant_modes: list[tuple[float, float]] | None = None,
                 wait: bool = False) -> tuple[DesignResult, dict]:  # fmt: skip
        """design(req) and its to_dict(plant_modes), both in the child: the curves and
        the insensitivity band cost the caller's process nothing (the Design tab's
        redraw, REST's design answers). A request answered before (with these plant
        modes) is answered from the cache, its refusal too; a budget overrun is not kept."""
        key = (type(req).__name__, req.model_dump_json(),
               tuple(tuple(m) for m in plant_modes or ()))  # fmt: skip
        with self._cache_lock:
            kept = self._cache.get(key)
            if kept is not None:
                self._cache.move_to_end(key)
        if kept is None:
            try:
                parts = self.call(_design_parts, req.model_dump(), plant_modes, True, wait=wait)
                kept = pickle.dumps(("ok", parts))
            except ValueError as exc:  # the design's own refusal: as deterministic
                kept = pickle.dumps(("error", str(exc)))
            with self._cache_lock:
                self._cache[key] = kept
                while len(self._cache) > CACHE_SIZE:
                    self._cache.popitem(last=False)
        kind, parts = pickle.loads(kept)  # a fresh copy: no caller shares a cached dict
        if kind == "error":
            raise ValueError(parts)
        times, amps, spec, extra, out = parts
        return DesignResult(req, ImpulseSequence(times, amps), spec, extra), out

    def cached(self) -> int:
        """How many answers run_dict keeps now."""
        with self._cache_lock:
            return len(self._cache)

    def call(self, fn: Callable, *args: object, wait: bool = False) -> object:
        """fn(*args) in a child, on the budget; `wait` for a free worker, or refuse."""
        if not self._slots.acquire(blocking=wait):
            raise DesignBusyError(f"{DESIGN_WORKERS} designs are running: try again shortly")
        try:
            return self._call(fn, args)
        finally:
            self._slots.release()

    def running(self) -> int:
        """How many calls are in a child now."""
        with self._idle_lock:
            return self._running

    def pids(self) -> list[int]:
        """The waiting children's process ids (diagnostics and tests)."""
        with self._idle_lock:
            return [c.proc.pid for c in self._idle]

    def _call(self, fn: Callable, args: tuple) -> object:
        with self._idle_lock:
            child = self._idle.pop() if self._idle else None
            self._running += 1
        try:
            return self._call_in(child or _Child(self.nice), fn, args)
        finally:
            with self._idle_lock:
                self._running -= 1

    def _call_in(self, child: _Child, fn: Callable, args: tuple) -> object:
        kept = False
        try:
            try:
                child.jobs.send((fn, args))
                if not child.results.poll(self.budget_s):
                    raise DesignBudgetError(
                        f"the design ran past its {self.budget_s:g} s budget and was "
                        "cancelled: ask for fewer modes, ranges or a narrower band"
                    )
                msg = child.results.recv()
            except (EOFError, OSError):
                raise RuntimeError("the design process died") from None
            child.calls += 1
            kept = msg[0] != "crash" and child.calls < RECYCLE_AFTER
        finally:
            if kept:
                with self._idle_lock:
                    self._idle.append(child)
            else:  # overran, died, crashed or served its share: a fresh one next time
                child.stop()
        if msg[0] == "error":
            raise ValueError(msg[1])
        if msg[0] == "crash":
            raise RuntimeError(msg[1])
        return msg[1]
