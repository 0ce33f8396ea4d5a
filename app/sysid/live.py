"""The identification procedure run live on the crane, through its own drives.

Same steps as `identify_frequencies` (move, measure, find peaks, shape the found modes
away, repeat until nothing new), but every move is made by the live runtime: the
pendant holds the axis, the drive channel's shaper is the identification shaper, and
the camera samples the hook angles the physics thread reports. The workspace is too
short for a minute of coasting at full speed, so the reference command is a full move
of `distance_m` (SPEC sec. 5: "a full move whose distance does not cancel the mode"),
measured at rest after it; successive runs alternate direction, and an odd count ends
with a move back, so the crane ends where it started. Before each run the load is
steadied (put at rest under the drives), so a run sees only its own move's residual,
as each offline run starts from rest. With `amplitudes`, one SMA-shaped run per mode
follows (see `_amplitudes`).
An operator's press, an e-stop or a fault aborts the run, and the axis' own shaper
and the clock rate are put back in every case.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.design.jobs import DesignBudgetError, DesignBusyError, DesignRunner
from app.live.runtime import ConflictError, Runtime
from app.live.trial_lock import TrialLockedError
from app.sysid.camera import Camera
from app.sysid.issi import ESTIMATORS, Issi, fit_channels
from app.sysid.procedure import (
    Identification,
    amplified_response,
    amplifier,
    amplitude_result,
)
from app.sysid.records import DEFAULT_COLUMNS, identify_records
from shapers import ImpulseSequence

SOURCE = "sysid"
WAIT_S = 0.005  # poll period while the physics thread runs the clock
HEADLESS_STEP_S = 0.02  # without a physics thread the run advances the crane itself
RECORDS_BUDGET_S = 30.0  # a dozen minute-long records take a few seconds


class IdentificationAbortedError(RuntimeError):
    pass


@dataclass(frozen=True)
class LiveSettings:
    axis: str = "bridge"
    estimator: str = "parametric"
    distance_m: float = 2.0
    record_s: float = 40.0
    max_iterations: int = 5  # runs: searches and SMA confirmations
    speed: float = 4.0  # simulated seconds per wall second during the run
    amplitudes: bool = False  # then one SMA-shaped run per mode: per-impulse amplitudes
    camera: Camera = field(default_factory=Camera)
    confirm: tuple[float, ...] = ()  # frequencies (Hz) the user asks SMA runs for

    def __post_init__(self) -> None:
        if self.axis not in ("bridge", "trolley"):
            raise ValueError(f"axis: must be bridge or trolley, got {self.axis!r}")
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"estimator: must be fft or parametric, got {self.estimator!r}")
        if not 0.3 <= self.distance_m <= 8.0:
            raise ValueError("distance_m: must be within 0.3-8 m")
        if not 10.0 <= self.record_s <= 300.0:
            raise ValueError("record_s: must be within 10-300 s")
        if not 1 <= self.max_iterations <= 8:
            raise ValueError("max_iterations: must be within 1-8")
        if not 0.1 <= self.speed <= 16:
            raise ValueError("speed: must be within 0.1-16")
        if len(self.confirm) > 4 or not all(0.05 <= f <= 3.0 for f in self.confirm):
            raise ValueError("confirm: at most 4 frequencies, each within 0.05-3 Hz")


def executed(log: np.ndarray, axis: str, a_max: float) -> ImpulseSequence:
    """The drive's acceleration steps as logged, as impulses in units of a_max: for the
    kinematic drive (acceleration held over each step) this is the total shaper."""
    a = log[:, 1 if axis == "bridge" else 2] / a_max
    da = np.diff(np.concatenate([[0.0], a, [0.0]]))
    t = np.concatenate([log[:, 0], [log[-1, 0] + (log[1, 0] - log[0, 0])]])
    keep = np.abs(da) > 1e-12
    return ImpulseSequence(t[keep] - t[keep][0], da[keep])


def cancelled_hz(distance_m: float, v_max: float, f_hi: float = 3.0) -> list[float]:
    """Frequencies a full move of this distance leaves no residual at: its coast time
    T = d / v_max multiplies every mode's residual by 2|sin(pi f T)|."""
    T = distance_m / v_max
    return [k / T for k in range(1, int(f_hi * T) + 1)]


class LiveIdentification:
    """One identification run on the live crane. start() runs it in a thread;
    run() runs it in the caller's (headless: it advances the crane itself)."""

    def __init__(
        self,
        rt: Runtime,
        settings: LiveSettings,
        on_change: Callable[[LiveIdentification], None] | None = None,
    ) -> None:
        self.rt, self.s = rt, settings
        self.on_change = on_change
        self.state = "idle"  # idle, moving, recording, estimating, done, aborted, failed
        self.message = ""
        self.progress = 0.0
        self.iteration = 0
        self.records: list[dict] = []  # per run: t, y1, y2 (camera), peaks, new, shaper
        self.ident = Identification(settings.axis)
        self.live_t: list[float] = []  # the record being taken (true angles, rad)
        self.live_y: list[tuple[float, float]] = []
        self._abort = ""
        self._thread: threading.Thread | None = None
        self._recording = False
        self._last_notify = 0.0
        self._config = rt.config  # a configuration swap mid-run invalidates the records
        # runs expected, for the progress bar: frequency runs (at most), one per mode
        self._planned = settings.max_iterations + (3 if settings.amplitudes else 0)

    # -- control ------------------------------------------------------------------
    @property
    def busy(self) -> bool:
        return self.state in ("moving", "recording", "estimating")

    def start(self) -> None:
        self._check_ready()
        self.state = "moving"
        self._thread = threading.Thread(target=self._run_safe, name="dualhoist-sysid", daemon=True)
        self._thread.start()

    def run(self) -> Identification:
        self._check_ready()
        self.state = "moving"
        self._run_safe()
        if self.state != "done":
            raise IdentificationAbortedError(self.message)
        return self.ident

    def abort(self, reason: str = "aborted by the user") -> None:
        if self.busy:
            self._abort = reason

    def status(self) -> dict:
        """What a client needs to follow the run (JSON-ready; records stay here)."""
        s = self.s
        return {
            "state": self.state,
            "message": self.message,
            "progress": self.progress,
            "iteration": self.iteration,
            "settings": {
                "axis": s.axis,
                "estimator": s.estimator,
                "distance_m": s.distance_m,
                "record_s": s.record_s,
                "max_iterations": s.max_iterations,
                "speed": s.speed,
                "amplitudes": s.amplitudes,
                "confirm": list(s.confirm),
            },
            # copies: the run's thread adds amplitudes to these dicts while clients read
            "iterations": [dict(i) for i in self.ident.iterations],
            "modes": [dict(m) for m in self.ident.modes],
            **self.ident.issi,
        }

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    # -- the procedure --------------------------------------------------------------
    def _check_ready(self) -> None:
        rt = self.rt
        if rt.fault or rt.pendant_state().estop:
            raise ConflictError("the crane is faulted or e-stopped: reset it first")
        if not rt.at_rest():
            raise ConflictError("identification needs the crane at rest")
        if rt.trial_locked:  # it changes shapers and time scale: the trial's lock says why
            t = rt.trial
            raise TrialLockedError(t.name, t.state, "identification")
        self._direction()  # raises if the move does not fit the travel either way

    def _direction(self) -> int:
        """Toward the side with more room; the move must fit (it comes back next run)."""
        ch = self._channels()[0]
        sv = self.rt.drive(ch)
        room_up, room_down = sv.upper - sv.position, sv.position - sv.lower
        margin = 0.3  # braking and shaper overshoot, m
        if max(room_up, room_down) < self.s.distance_m + margin:
            raise ValueError(
                f"distance_m: {self.s.distance_m:.2f} m does not fit the free travel "
                f"({max(room_up, room_down):.2f} m): shorten it or move the crane"
            )
        return 1 if room_up >= room_down else -1

    def _channels(self) -> tuple[str, ...]:
        return ("bridge",) if self.s.axis == "bridge" else ("trolley_1", "trolley_2")

    def _run_safe(self) -> None:
        rt, s = self.rt, self.s
        saved = rt.shaper(s.axis)
        saved_seq = rt.shaper_sequence(s.axis)
        saved_scale = rt.time_scale
        unlisten = rt.subscribe_pendant(self._on_pendant)
        rt.add_observer(self._observe)
        try:
            if rt.running:
                rt.set_time_scale(s.speed)
            self._procedure()
            self._return(saved_seq)
            self.state, self.progress = "done", 1.0
            found = ", ".join(f"{m['frequency_hz']:.4f}" for m in self.ident.modes)
            self.message = f"{len(self.ident.modes)} modes in {len(self.ident.iterations)} " + (
                f"runs: {found} Hz" if found else "runs: no mode stood out of the record"
            )
        except IdentificationAbortedError as exc:
            self.state, self.message = "aborted", str(exc)
        except Exception as exc:  # report, never leave the crane half-configured
            self.state, self.message = "failed", f"{type(exc).__name__}: {exc}"
        finally:
            self._recording = False
            rt.release(source=SOURCE)
            rt.remove_observer(self._observe)
            unlisten()
            rt.set_time_scale(saved_scale)  # first: an operator who took over drives at 1x
            if rt.config is self._config:  # (a new configuration brought its own shapers)
                rt.set_shaper_when_idle(s.axis, saved_seq, saved["label"], saved["enabled"],
                                        follow=saved.get("follow_type"))  # fmt: skip
            self._notify(force=True)

    def _procedure(self) -> None:
        s = self.s
        issi = Issi(s.estimator, s.max_iterations, s.confirm)
        self.ident.iterations = issi.iterations  # the same list: the table follows it
        direction = self._direction()
        self._start_pos = self.rt.drive(self._channels()[0]).position
        while (run := issi.next_run()) is not None:
            it = len(issi.iterations) + 1
            self.iteration = it
            self.progress = (it - 1) / self._planned
            self._move(direction, run.shaper, it, f"sysid {run.spec}", run.kind)
            t, y1, y2 = self._record(it)
            self.state, self.message = "estimating", f"run {it}: estimating ({s.estimator})"
            self._notify(force=True)
            row = issi.take(t, np.column_stack([y1, y2]), run)
            self.records.append(
                {"t": t, "y1": y1, "y2": y2, "peaks_hz": row["peaks_hz"], "shaper": run.shaper}
            )
            self._notify(force=True)
            direction = -direction
        self.ident.issi = issi.to_dict()
        self.ident.modes = fit_channels(*issi.first, issi.found) if issi.found else []
        if s.amplitudes and self.ident.modes:
            self._amplitudes(direction, len(self.ident.iterations))

    def _return(self, shaper: ImpulseSequence) -> None:
        """An odd number of runs leaves the crane a move away: bring it back with the
        axis' own shaper, as an operator would."""
        rt, s = self.rt, self.s
        off = self._start_pos - rt.drive(self._channels()[0]).position
        if abs(off) < 0.05:
            return
        rt.set_shaper(s.axis, shaper, "sysid return", True)
        self.state, self.message = "moving", f"returning {abs(off):.2f} m to the start"
        self._notify(force=True)
        self._hold(1 if off > 0 else -1, abs(off))

    def _hold(self, direction: int, distance: float) -> None:
        """The reference move: the trapezoid of a hold for distance / v_max (to v_max at
        max_accel, on, and down at max_accel), planned by the physics thread as a move of
        exactly `distance` (so it ends there at any time scale), then rest."""
        rt, s = self.rt, self.s
        try:
            moved = rt.move_by(s.axis, direction, distance, source=SOURCE)
        except ConflictError as exc:
            raise IdentificationAbortedError(f"the move was refused: {exc}") from None
        if not moved:
            raise IdentificationAbortedError("the pendant refused the move (e-stop latched)")
        self._wait(rt.at_rest)

    def _amplitudes(self, direction: int, runs: int) -> None:
        """Amplitude identification: one SMA-shaped move per mode (see identify_amplitudes).
        The total shaper factor comes from the drive motion as executed, logged every
        step (the hold is whatever the clock allowed, the ramps are the channel's), not
        from the nominal reference x SMA."""
        rt, modes = self.rt, self.ident.modes
        lim = rt.config.limits
        self._planned = runs + len(modes)
        for k, m in enumerate(modes):
            it = runs + k + 1
            self.iteration = it
            self.state = "estimating"
            self.message = f"run {it}: designing the SMA shaper for {m['frequency_hz']:.4f} Hz"
            self._notify(force=True)
            sma = amplifier(modes, k)
            with rt.recording_accelerations() as steps:
                self._move(direction, sma, it, f"sysid sma:{m['frequency_hz']:.4f}")
            log = np.array(steps)
            t, y1, y2 = self._record(it)
            res = amplitude_result(m, sma, executed(log, self.s.axis, lim.max_accel),
                                   *amplified_response(t, y1, y2, m))  # fmt: skip
            m["per_impulse_deg"] = res["per_impulse_deg"]
            m["total_shaper_factor"] = res["total_shaper_factor"]
            self.records.append(
                {"t": t, "y1": y1, "y2": y2, "peaks_hz": [], "shaper": sma,
                 "amplified_hz": m["frequency_hz"]}
            )  # fmt: skip
            self._notify(force=True)
            direction = -direction

    def _move(
        self, direction: int, shaper: ImpulseSequence | None, it: int, spec: str,
        kind: str = "search",
    ) -> None:  # fmt: skip
        """One reference move through the pendant, with `shaper` on the axis."""
        rt, s = self.rt, self.s
        rt.steady()  # every run starts from rest, as offline: the last one's swing is gone
        rt.set_shaper(s.axis, shaper or ImpulseSequence.impulse(), spec, True)
        self.state = "moving"
        what = "unshaped" if shaper is None else f"shaped ({shaper.n} impulses)"
        if kind == "confirm":
            what = f"SMA-shaped to confirm a candidate ({shaper.n} impulses)"
        self.message = f"run {it}: {'+' if direction > 0 else '-'}{s.distance_m:.2f} m, {what}"
        self._notify(force=True)
        self._hold(direction, s.distance_m)

    def _record(self, it: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rt, s = self.rt, self.s
        self.live_t, self.live_y = [], []
        self.state = "recording"
        self._recording = True
        self._notify(force=True)  # a new state is told at once, not at the next throttle
        t_end = rt.sim_time + s.record_s
        t0 = rt.sim_time

        def done() -> bool:
            frac = min(1.0, (rt.sim_time - t0) / s.record_s)
            self.progress = min(1.0, (it - 1 + frac) / self._planned)
            self.message = f"run {it}: recording {rt.sim_time - t0:.0f} / {s.record_s:.0f} s"
            self._notify()
            return rt.sim_time >= t_end

        self._wait(done)
        self._recording = False
        t = np.array(self.live_t)
        y = np.degrees(np.array(self.live_y))
        cam = s.camera
        out = []
        for i in range(2):
            c = dataclasses.replace(cam, seed=cam.seed + 1000 * it + 7919 * i)
            out.append(c.measure(t, y[:, i]))
        return out[0][0], out[0][1], out[1][1]

    # -- plumbing -------------------------------------------------------------------
    def _observe(self, rt: Runtime) -> None:
        # physics thread, every 20 ms of simulated time: keep it to a few floats
        if self._recording:
            ph1, ph2, th1, th2 = rt.hook_angles()
            self.live_t.append(rt.sim_time)
            self.live_y.append((ph1, ph2) if self.s.axis == "bridge" else (th1, th2))

    def _on_pendant(self, ev) -> None:
        if ev.source == SOURCE:
            return
        if ev.action in ("press", "step"):
            self._abort = f"operator took over ({ev.source} pressed {ev.axis})"
        elif ev.action == "estop":
            self._abort = "e-stop"
        elif ev.action == "reset" and self.busy:
            self._abort = "the crane was reset"

    def _wait(
        self, until: Callable[[], bool], may_abort: bool = True, limit_s: float = 3600
    ) -> None:
        """Until `until()` (nothing that must happen at a simulated instant waits here:
        the moves are planned by the physics thread, see _hold)."""
        rt = self.rt
        start = time.monotonic()
        while not until():
            rt.renew(SOURCE)  # a hung identification lets its hold lapse
            if may_abort and self._abort:
                raise IdentificationAbortedError(self._abort)
            if may_abort and rt.fault:
                raise IdentificationAbortedError(f"crane fault: {rt.fault}")
            if may_abort and rt.config is not self._config:
                raise IdentificationAbortedError("the crane's configuration was changed")
            if time.monotonic() - start > limit_s:
                return
            if rt.running:
                time.sleep(WAIT_S)
            else:
                rt.advance(HEADLESS_STEP_S)

    def _notify(self, force: bool = False) -> None:
        now = time.monotonic()
        if force:
            self.rt.identification_state(self.state, self.message)
        if self.on_change is not None and (force or now - self._last_notify > 0.2):
            self._last_notify = now
            try:
                self.on_change(self)
            except Exception as exc:  # a display bug must not stop the procedure
                print(f"dualhoist sysid display: {exc!r}", flush=True)


class LiveRuns:
    """The crane's one identification slot, shared by the viser panel and the REST API:
    a run started from either shows in both. It also reads a lab's records (CSV), in a
    child process on a time budget (the fits would hold the GIL the physics thread
    needs), and keeps the last answer for every surface."""

    def __init__(self, rt: Runtime) -> None:
        self.rt = rt
        self.current: LiveIdentification | None = None
        self.listeners: list[Callable[[LiveIdentification], None]] = []
        self.records_listeners: list[Callable[[dict], None]] = []
        self.records_result: dict | None = None
        self._records = DesignRunner(budget_s=RECORDS_BUDGET_S, workers=1)
        self._lock = threading.Lock()

    def identify_records(
        self,
        texts: list[str],
        names: list[str] | None = None,
        columns: tuple[str, ...] = DEFAULT_COLUMNS,
        estimator: str = "parametric",
        confirm: tuple[float, ...] = (),
    ) -> dict:
        """The ISSI procedure over a lab's records (see app.sysid.records). ValueError
        naming the bad record; DesignBusyError while another analysis runs."""
        try:
            out = self._records.call(identify_records, texts, names, columns, estimator,
                                     confirm)  # fmt: skip
        except DesignBusyError:
            raise DesignBusyError(
                "another records analysis is running: try again shortly"
            ) from None
        except DesignBudgetError:
            raise ValueError(
                f"records: the analysis ran past its {RECORDS_BUDGET_S:g} s budget; "
                "give fewer or shorter records"
            ) from None
        except RuntimeError as exc:  # a fault in the analysis: said as it is, never a 500
            raise ValueError(f"records: the analysis failed ({exc})") from None
        self.records_result = out
        for fn in list(self.records_listeners):
            fn(out)
        return out

    def clear_records(self) -> None:
        """Start the records over: no analysis to show (GET /api/sysid/records: 404)."""
        self.records_result = None

    def start(self, settings: LiveSettings) -> LiveIdentification:
        with self._lock:
            if self.current is not None and self.current.busy:
                raise ConflictError("an identification run is already going")
            run = LiveIdentification(self.rt, settings, on_change=self._changed)
            run.start()
            self.current = run
        self._changed(run)
        return run

    def _changed(self, run: LiveIdentification) -> None:
        for fn in list(self.listeners):
            fn(run)

    def apply_identified(self) -> dict:
        """The last run's modes as the axis shaper: a convolved ZV at each identified
        frequency with its damping. ValueError when there is nothing to apply;
        ConflictError while the axis moves. Returns the axis' shaper."""
        from shapers import TargetMode, design_shaper, to_spec

        run = self.current
        if run is None or run.busy or not run.ident.modes:
            raise ValueError("run: no finished identification with modes to apply")
        targets = [
            TargetMode(m["frequency_hz"], max(0.0, m["damping_ratio"] or 0.0))
            for m in run.ident.modes
        ]
        return self.rt.set_shaper(
            run.s.axis, design_shaper("zv", targets), to_spec("zv", targets), True
        )

    def status(self) -> dict:
        run = self.current
        if run is None:  # same keys as a run's status, so clients need no special case
            return {"state": "idle", "message": "no run yet", "progress": 0.0, "iteration": 0,
                    "settings": None, "iterations": [], "modes": []}  # fmt: skip
        return run.status()
