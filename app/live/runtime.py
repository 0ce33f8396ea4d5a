"""The live runtime: owns plant, drive channels, shapers and pendant; steps physics
in its own thread at a fixed rate locked to the wall clock; publishes snapshots.

This is the service's face: commands in (pendant actions, configuration, shapers,
trials, steady, pause, time scale, recordings), snapshots and typed events out
(app.live.events). Callbacks from viser and FastAPI only call these methods (which
take the lock); nothing else touches the simulator, servos, channels or the lock.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from app.follow import at_lengths, per_mode, phase_taps
from app.live.channels import AxisChannel, run_ticks
from app.live.events import (
    ConfigChanged,
    EStopChanged,
    EventBus,
    FaultChanged,
    IdentificationChanged,
    ModesChanged,
    PendantChanged,
    ShaperChanged,
    TrialChanged,
)
from app.live.mode_follow import ModeFollower
from app.live.pendant import MODES as PENDANT_MODES
from app.live.pendant import Pendant, PendantEvent
from app.live.snapshot import Snapshot
from plant import (
    CraneConfig,
    ModeMap,
    Simulator,
    axis_modes,
    modes,
    nominal,
    select_axis_modes,
)
from plant.drives import crane_servos
from shapers import (
    MAX_DURATION_S,
    MAX_SPEC_IMPULSES,
    ImpulseSequence,
    TargetMode,
    check_size,
    design_shaper,
    shaper_type,
    to_spec,
)

CHANNELS = ("bridge", "trolley_1", "trolley_2", "hoist_1", "hoist_2")
DRIVE_INDEX = {
    "bridge": 0,
    "trolley_1": 2,
    "trolley_2": 3,
    "hoist_1": 4,
    "hoist_2": 5,
}  # plant AXES
SHAPER_AXES = {
    "bridge": ("bridge",),
    "trolley": ("trolley_1", "trolley_2"),
    "hoist": ("hoist_1", "hoist_2"),
}
HISTORY_S = 20.0  # the schedules' frequency history, s of snapshots
LIVE_HISTORY_S = 120.0  # the live plots' record (the Drive tab exports the last 60 s)
REACH_MAX = 0.5  # |sep - L| / (L1 + L2): about 30 degrees of cable tilt at most
# the separation guard (app.live.chain) brakes trolleys and hoists together, before the
# four-bar runs out of reach: their places in CHANNELS
GUARDED = np.array([CHANNELS.index(n) for n in ("trolley_1", "trolley_2", "hoist_1", "hoist_2")])
MAX_BATCH = 50  # ticks per compiled call: leases and steps are read between calls
SNAPSHOT_HZ = 30.0
WAKE_SIM_S = 1.0 / SNAPSHOT_HZ  # simulated time between two wakes, at most
OBSERVE_S = 0.02
IDLE_RETUNE_EVERY = 10  # snapshots between two retunes of an idle follow axis (hoisting)


class ConflictError(RuntimeError):
    """The request needs the crane at rest (or not faulted) and it is not."""


# What a live axis shaper may be (issue 13): the physics thread convolves it every step.
MAX_LIVE_IMPULSES = MAX_SPEC_IMPULSES
MAX_LIVE_DURATION_S = MAX_DURATION_S


def default_shapers(c: CraneConfig) -> dict[str, tuple[ImpulseSequence, str]]:
    """ZV at the trolley mode; convolved ZV over the bridge modes (modal analysis)."""
    out = {"hoist": (ImpulseSequence.impulse(), "none")}
    for axis in ("trolley", "bridge"):
        targets = [TargetMode(m.frequency_hz, m.damping_ratio) for m in axis_modes(c, axis)]
        out[axis] = (
            (design_shaper("zv", targets), to_spec("zv", targets))
            if targets
            else (ImpulseSequence.impulse(), "none")
        )
    return out


def check_live_shaper(seq: ImpulseSequence) -> None:
    """ValueError unless seq can run on a live axis (sum 1, bounded size and length)."""
    check_size(seq, "a live shaper")
    if abs(seq.gain - 1.0) > 1e-9:
        raise ValueError("a shaper for a live axis must have amplitudes summing to 1")


@dataclass(frozen=True)
class DriveState:
    """One drive channel as seen from outside: read-only."""

    position: float
    velocity: float
    lower: float
    upper: float
    max_velocity: float
    max_accel: float
    commanded: float  # the operator's rate-limited command before shaping, m/s


@dataclass
class _Crane:
    """Everything that one configuration builds; swapped in whole or not at all."""

    config: CraneConfig
    sim: Simulator
    modes: list
    servos: dict
    channels: dict
    defaults: dict  # axis -> (sequence, spec) from this configuration's modes


class Runtime:
    """The live crane. rate_hz physics steps per second of wall clock."""

    def __init__(
        self,
        config: CraneConfig | None = None,
        rate_hz: float = 1000.0,
        build_mode_map: Callable[[CraneConfig], ModeMap] | None = None,
    ) -> None:
        """build_mode_map: how to build a configuration's ModeMap (the server builds it
        in a child process); without one the modes follow hoisting by exact analyses."""
        if not 100 <= rate_hz <= 10000:
            raise ValueError("rate_hz must be within 100-10000")
        self.rate_hz = float(rate_hz)
        self.h = 1.0 / self.rate_hz
        self._lock = threading.RLock()
        self.pendant = Pendant(sim_clock=lambda: self.sim_time)
        self.sim_time = 0.0
        self.paused = False
        self.time_scale = 1.0  # simulated seconds per wall second (scripted runs go faster)
        self.overruns = 0
        self.cpu_share = 0.0  # physics thread CPU / wall time, measured while running
        self.steps = 0
        self.fault = ""
        # called from the physics thread every OBSERVE_S of simulated time (trials)
        self.observers: list[Callable[[Runtime], None]] = []
        # (t, bridge, trolley 1 acceleration) per step while a list (the drives as executed)
        self.accel_log: list[tuple[float, float, float]] | None = None
        self._observe_every = max(1, int(round(OBSERVE_S * self.rate_hz)))
        self._thread: threading.Thread | None = None
        self._running = False
        self._snapshot: Snapshot | None = None
        self._snap_seq = 0
        self.history: deque = deque(maxlen=int(LIVE_HISTORY_S * SNAPSHOT_HZ))
        self.labels: dict[str, str] = {}
        self._seqs: dict[str, ImpulseSequence] = {}
        self.shaping: dict[str, bool] = {"bridge": True, "trolley": True, "hoist": True}
        # axes whose shaper follows the crane's modes (the defaults do; a custom one not)
        self.follow: dict[str, bool] = {"bridge": True, "trolley": True, "hoist": False}
        self._retune: set[str] = set()  # follow axes waiting for rest to be retuned
        self.follow_kind: dict[str, str] = {"bridge": "zv", "trolley": "zv"}  # when following
        # per follow axis, (t, damped Hz of each mode) while hoisting: the schedule's past
        self._mode_hist: dict[str, deque] = {}
        self._last_hoisting = -np.inf  # sim time the hoists last moved
        self._scheduled_s = 0.0  # the longest scheduled shaper since they started
        self._moment_ref: dict[str, float] = {}  # per follow axis while scheduling (M)
        self._delay_hist: dict[str, deque] = {}  # (t, taps' moment, delay given to inputs)
        self.bus = EventBus()
        self.trial: TrialChanged | None = None  # the trial loaded, if any (blind or not)
        self.pendant.on_change = self._pendant_changed
        self._acc = np.zeros((MAX_BATCH, 6))  # a batch's drive accelerations
        self._wake = threading.Event()  # set by a pendant command: step now, not later
        self.pendant.on_command = self._wake.set
        self.follower = ModeFollower(build_mode_map)
        self._install(self._build(config or nominal()), keep_shapers=False)
        # compile the drive chain (or load it from numba's cache) now, not in the first
        # live batch: a cold cache takes seconds, and the batch runs under the lock
        chans = [self.channels[n] for n in CHANNELS]
        run_ticks(chans, np.zeros(len(CHANNELS), np.int64), self.sim.dp, self.sim.dv,
                  self.h, self._guard, GUARDED, self._acc[:0])  # fmt: skip
        chans[0].predicted_stop(compiled=True)

    # -- events ----------------------------------------------------------------------
    def subscribe(self, fn: Callable) -> Callable[[], None]:
        """Typed events (app.live.events) of every state change; returns unsubscribe."""
        return self.bus.subscribe(fn)

    def subscribe_pendant(self, fn: Callable[[PendantEvent], None]) -> Callable[[], None]:
        """Every pendant log entry (press, release, ...) as it happens; returns unsubscribe."""
        self.pendant.listeners.append(fn)

        def unsubscribe() -> None:
            if fn in self.pendant.listeners:
                self.pendant.listeners.remove(fn)

        return unsubscribe

    def log(self, source: str, action: str, **kw: object) -> None:
        """Add an entry to the pendant's event log (trials store it with the trial)."""
        self.pendant.log(source, action, **kw)

    def pendant_log_length(self) -> int:
        """Entries ever logged (the number the next one gets)."""
        return self.pendant.events.total

    def pendant_log(self, start: int = 0) -> list[PendantEvent]:
        """The pendant's log from entry `start` on, as far as the ring still keeps it."""
        return self.pendant.events.since(start)[1]

    def _pendant_changed(self, what: str) -> None:
        p = self.pendant
        if what == "estop":
            self.bus.publish(EStopChanged(p.estop))
        else:
            self.bus.publish(PendantChanged(p.mode, p.step_x, p.step_y))

    def _publish_config(self) -> None:
        self.bus.publish(
            ConfigChanged(self.config.to_dict(), tuple(m.frequency_hz for m in self.modes))
        )

    def _publish_shaper(self, axis: str) -> None:
        seq = self._seqs[axis]
        self.bus.publish(
            ShaperChanged(axis, self.labels[axis], self.shaping[axis], seq.n, seq.duration)
        )

    # -- configuration: built whole on a candidate, swapped in only on success ----------
    def _build(self, c: CraneConfig) -> _Crane:
        """Everything a configuration needs, checked: ValueError names what is wrong."""
        try:
            with np.errstate(all="raise"):
                sim = Simulator(c)
                ms = modes(c)
        except (ValueError, FloatingPointError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise ValueError(f"config: this crane has no sound equilibrium ({exc})") from None
        freqs = np.array([m.frequency_hz for m in ms], float)
        if not (np.all(np.isfinite(freqs)) and np.all(freqs > 0)):
            raise ValueError("config: the modal analysis of this crane is not finite")
        if not (np.all(np.isfinite(sim.tensions)) and np.all(sim.tensions > 0)):
            raise ValueError("config: a cable would be slack at rest")
        trial = Simulator(c)  # one step at rest must stay at rest (no overflow or fault)
        if trial.step(np.zeros(6), self.h) != "ok" or not np.all(np.isfinite(trial.y)):
            raise ValueError("config: the simulation of this crane faults at rest")
        servos = crane_servos(c, sim.dp)
        channels = {n: AxisChannel(n, servos[n], self.h, self._drive_state(i), i)
                    for n, i in DRIVE_INDEX.items()}  # fmt: skip
        return _Crane(c, sim, ms, servos, channels, default_shapers(c))

    def _install(self, crane: _Crane, keep_shapers: bool) -> None:
        self.config, self.sim = crane.config, crane.sim
        self.follower.reset(crane.config, crane.modes)
        self.servos, self.channels = crane.servos, crane.channels
        lim = crane.config.limits
        self._guard = np.array([lim.min_trolley_separation, crane.config.payload_length,
                                REACH_MAX])  # fmt: skip
        if not keep_shapers:
            for axis, (seq, label) in crane.defaults.items():
                self._seqs[axis], self.labels[axis] = seq, label
                self.follow[axis] = axis != "hoist"
        self._retune.clear()
        for axis, seq in self._seqs.items():
            for ch in SHAPER_AXES[axis]:
                self.channels[ch].set_shaper(seq, self.shaping[axis])
        was = self.fault
        self.fault = ""
        self._publish()
        self._publish_config()
        for axis in SHAPER_AXES:
            self._publish_shaper(axis)
        if was:
            self.bus.publish(FaultChanged("ok"))

    def _drive_state(self, i: int) -> Callable[[], tuple[float, float]]:
        """(position, velocity) of drive i, read from the simulator: its one owner."""

        def state() -> tuple[float, float]:
            v = float(self.sim.dv[i])
            return float(self.sim.dp[i]), (0.0 if abs(v) < 1e-12 else v)

        return state

    def _at(self, c: CraneConfig) -> CraneConfig:
        mid = (self.sim.dp[0], 0.5 * (self.sim.dp[2] + self.sim.dp[3]))
        return c.replace(start_x=float(mid[0]), start_y=float(mid[1]))

    def set_config(self, c: CraneConfig) -> None:
        """Swap the configuration at rest (at the present bridge and trolley midpoint).
        Refused (ConflictError, ValueError) it leaves everything as it was."""
        with self._lock:
            if not self.at_rest():
                raise ConflictError("configuration changes need the crane at rest")
            crane = self._build(self._at(c))
            self.trial = None
            self._install(crane, keep_shapers=False)

    def load_trial(
        self,
        c: CraneConfig,
        shapers: dict[str, tuple[ImpulseSequence, str]],
        shaped: bool,
        pendant_mode: str,
        step_x: float,
        blind: bool = False,
        step_y: float | None = None,
    ) -> None:
        """One study trial: a fresh crane hanging at rest at c's start, its shapers on or
        off, the pendant mode and fixed steps (bridge leg, trolley leg); validated whole,
        then applied at once."""
        for seq, _ in shapers.values():
            check_live_shaper(seq)
        if pendant_mode not in PENDANT_MODES:
            raise ValueError(f"pendant_mode: one of {PENDANT_MODES}, got {pendant_mode!r}")
        for name, v in (("step_x", step_x), ("step_y", step_y)):
            if v is not None and not 0 < v <= 10:
                raise ValueError(f"{name}: must be in (0, 10] m, got {v!r}")
        with self._lock:
            if not self.at_rest():
                raise ConflictError("a trial is loaded with the crane at rest")
            crane = self._build(c)  # everything checked: from here on nothing can refuse
            self.pendant.release(source="study")
            self.pendant.set_steps(step_x=step_x, step_y=step_y)
            self.pendant.set_mode(pendant_mode, source="study")
            for axis, (seq, label) in shapers.items():
                self._seqs[axis], self.labels[axis] = seq, label
                self.shaping[axis] = shaped
                self.follow[axis] = False  # the protocol's shapers, as the study defines
            self.trial = TrialChanged("loaded", blind, "shaped" if shaped else "unshaped")
            self._install(crane, keep_shapers=True)  # its snapshot already knows "blind"
            self.bus.publish(self.trial)

    def identification_state(self, state: str, message: str) -> None:
        """An identification run reports its state (every surface shows it)."""
        self.bus.publish(IdentificationChanged(state, message))

    def trial_state(self, state: str) -> None:
        """A trial monitor reports its state (running, done, aborted)."""
        if self.trial is not None:
            self.trial = TrialChanged(state, self.trial.blind, self.trial.condition)
            self.bus.publish(self.trial)

    def reset(self) -> None:
        """Back to the configured start, hanging at rest; clears faults and e-stop."""
        with self._lock:
            self.pendant.holds.clear()
            self.pendant.reset(source="runtime")
            self._install(self._build(self.config), keep_shapers=True)

    def steady(self) -> None:
        """Put the payload at rest under the present drive positions, as a rigger steadies
        a load (an undamped crane would swing for ever). Needs the drives at rest."""
        with self._lock:
            if not self.at_rest():
                raise ConflictError("steadying the load needs the drives at rest")
            dp = self.sim.dp
            here = self.config.replace(
                start_x=float(dp[0]),
                start_y=float(0.5 * (dp[2] + dp[3])),
                trolley_separation=float(dp[3] - dp[2]),
                cable_length_1=float(dp[4]),
                cable_length_2=float(dp[5]),
            )
            self.sim = Simulator(here)  # the channels read their drives from it
            self.pendant.log("runtime", "steady")
            self._publish()

    def at_rest(self) -> bool:
        return all(ch.idle for ch in self.channels.values())

    def axis_idle(self, axis: str) -> bool:
        """The pendant axis (bridge, trolley, hoist) is at rest with nothing pending."""
        return all(self.channels[ch].idle for ch in SHAPER_AXES[axis])

    def moving(self) -> bool:
        return any(ch.state()[1] != 0.0 for ch in self.channels.values())

    def drive(self, channel: str) -> DriveState:
        """One drive channel's position, velocity and limits (a copy)."""
        ch = self.channels[channel]
        s = ch.servo
        x, v = ch.state()
        return DriveState(x, v, s.lower, s.upper, s.max_velocity, s.max_accel, ch.limited)

    def pose(self):
        """Hooks, cable tops, laser marks and angles now (plant.geometry.Pose)."""
        return self.sim.pose()

    @property
    def status(self) -> str:
        return self.fault or self.sim.status

    # -- observers and recordings --------------------------------------------------------
    def add_observer(self, fn: Callable[[Runtime], None]) -> None:
        """Call fn(runtime) from the physics thread every OBSERVE_S of simulated time."""
        with self._lock:
            if fn not in self.observers:
                self.observers.append(fn)

    def remove_observer(self, fn: Callable[[Runtime], None]) -> None:
        with self._lock:
            if fn in self.observers:
                self.observers.remove(fn)

    @contextlib.contextmanager
    def recording_accelerations(self) -> Iterator[list[tuple[float, float, float]]]:
        """Log (t, bridge, trolley 1 acceleration) of every physics step inside the block."""
        log: list[tuple[float, float, float]] = []
        with self._lock:
            self.accel_log = log
        try:
            yield log
        finally:
            with self._lock:
                self.accel_log = None

    # -- shapers -------------------------------------------------------------------
    def shaper(self, axis: str) -> dict:
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        return {
            "axis": axis,
            "enabled": self.shaping[axis],
            "spec": self.labels[axis],
            "follow": self.follow[axis],  # retuned to the modes as the cables change
            "follow_type": self.follow_kind.get(axis) if self.follow[axis] else None,
            **self._seqs[axis].to_dict(),
        }

    def shaper_sequence(self, axis: str) -> ImpulseSequence:
        return self._seqs[axis]

    def set_shaper(
        self, axis: str, seq: ImpulseSequence | None, label: str | None, enabled: bool | None
    ) -> dict:
        """Install seq (labelled label) and/or switch shaping; validated before applying."""
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        if seq is not None:
            check_live_shaper(seq)
        with self._lock:
            if seq is not None:
                if not self.axis_idle(axis):
                    raise ConflictError(f"the {axis} axis is moving; change its shaper at rest")
                self.labels[axis] = label or "custom"
                self._seqs[axis] = seq
                self.follow[axis] = False  # the user's shaper stays as it is
                self._retune.discard(axis)
            if enabled is not None:
                self.shaping[axis] = bool(enabled)
            for ch in SHAPER_AXES[axis]:
                if seq is not None:
                    self.channels[ch].set_shaper(seq, self.shaping[axis])
                else:
                    self.channels[ch].set_shaping(self.shaping[axis])
            self.pendant.log(
                "runtime",
                "shaper",
                axis=axis,
                detail=f"{self.labels[axis]} {'on' if self.shaping[axis] else 'off'}",
            )
            self._publish_shaper(axis)
            return self.shaper(axis)

    def set_shaper_when_idle(
        self, axis: str, seq: ImpulseSequence, label: str, enabled: bool,
        follow: str | None = None,
    ) -> bool:  # fmt: skip
        """set_shaper now if the axis is idle (True), else as soon as it stops (someone
        may still be driving it); a configuration swap before then cancels it.
        `follow` (a type) puts the axis back to following instead (seq is then unused):
        how an identification run hands back an axis that was following."""
        config = self.config

        def apply() -> None:
            if follow:
                self.follow_shaper(axis, follow)
                self.set_shaper(axis, None, None, enabled)
            else:
                self.set_shaper(axis, seq, label, enabled)

        def when_idle(rt: Runtime) -> None:
            if rt.config is not config:
                rt.remove_observer(when_idle)
            elif rt.axis_idle(axis):
                rt.remove_observer(when_idle)
                apply()

        with self._lock:
            if self.axis_idle(axis):
                apply()
                return True
            self.add_observer(when_idle)
            return False

    # -- stepping ---------------------------------------------------------------------
    def _commands(self) -> np.ndarray:
        """Read the pendant once for a batch: e-stop, new fixed steps queued; returns the
        held direction per channel (the drive's sign: hoist up = shorter cable)."""
        held, steps = self.pendant.commands()
        if self.pendant.estop:
            for ch in self.channels.values():
                if not ch.stopping and not ch.idle:
                    ch.emergency_stop()
        for req in steps:
            for name in req.channels:
                base = name.split("_")[0]
                dist = {"bridge": self.pendant.step_x, "trolley": self.pendant.step_y}.get(
                    base,
                    -self.pendant.step_z,  # hoist up = shorter cable
                )
                self.channels[name].queue_move(req.direction * dist)
        out = np.zeros(len(CHANNELS), np.int64)
        if not self.pendant.estop:
            for k, name in enumerate(CHANNELS):
                d = held.get(name, 0)
                out[k] = -d if name.startswith("hoist") else d
        return out

    def _run(self, n: int) -> None:
        """n physics ticks in batches of at most MAX_BATCH: the pendant read once per
        batch, the drive chain compiled (app.live.chain), the plant in one call; a batch
        ends where the observers are due (every OBSERVE_S) and at a fault."""
        every = self._observe_every
        while n > 0:
            held = self._commands()
            if self.fault:
                return
            m = min(n, MAX_BATCH)
            if self.observers:
                m = min(m, every - self.steps % every)
            acc = self._acc[:m]
            chans = [self.channels[name] for name in CHANNELS]
            run_ticks(chans, held, self.sim.dp, self.sim.dv, self.h, self._guard, GUARDED, acc)
            done = self.sim.run_steps(acc, self.h)
            for k in range(done):
                if self.accel_log is not None:
                    self.accel_log.append((self.sim_time, float(acc[k, 0]), float(acc[k, 2])))
                self.sim_time += self.h
            self.steps += done
            n -= done
            if self.observers and self.steps % every == 0:
                for fn in list(self.observers):
                    try:
                        fn(self)
                    except Exception as exc:  # an observer's bug must not stop the crane
                        self.remove_observer(fn)
                        self.pendant.log("runtime", "observer_error", detail=repr(exc))
            if self.sim.status != "ok":
                self.fault = self.sim.status
                for ch in self.channels.values():
                    ch.emergency_stop()
                self.pendant.log("runtime", "fault", detail=self.fault)
                self.bus.publish(FaultChanged(self.fault))
                return

    def advance(self, seconds: float, publish: bool = True) -> None:
        """Step the physics by `seconds` of simulated time at once (tests, headless).
        `publish` False skips the snapshot (a headless study bot reads the pose itself
        and nobody watches: the snapshot would be a fifth of its time)."""
        with self._lock:
            self._run(int(round(seconds * self.rate_hz)))
            if publish:
                self._publish()

    # -- thread -------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None:
            return
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="dualhoist-physics", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2)
            self._thread = None

    def pause(self) -> None:
        with self._lock:
            self.paused = True

    def resume(self) -> None:
        with self._lock:
            self.paused = False

    def set_time_scale(self, scale: float) -> None:
        """Run the clock `scale` times faster than the wall clock (0.1-16)."""
        scale = float(scale)
        if not 0.1 <= scale <= 16:
            raise ValueError(f"time_scale: must be within 0.1-16, got {scale}")
        with self._lock:
            self.time_scale = scale

    @property
    def running(self) -> bool:
        """True when the physics thread steps the crane (False: headless, advance())."""
        return self._thread is not None

    def _loop(self) -> None:
        t0 = time.monotonic()  # wall time at which `done` steps would be due
        done = 0
        scale = self.time_scale
        next_pub = t0  # snapshots on their own schedule, SNAPSHOT_HZ, whatever wakes us
        cpu0 = time.thread_time()
        cpu_t0 = t0
        while self._running:
            now = time.monotonic()
            with self._lock:
                if self.paused or self.time_scale != scale:
                    # the wall clock does not run while paused; a new scale starts from now
                    scale = self.time_scale
                    t0, done = now, 0
                due = int((now - t0) * self.rate_hz * scale) - done
                if due > self.rate_hz * scale * 0.25:  # a quarter second behind: skip it
                    self.overruns += 1
                    t0, done, due = now, 0, 0
                self._run(due)
                done += due
                if now >= next_pub:
                    self.cpu_share = (time.thread_time() - cpu0) / max(now - cpu_t0, 1e-9)
                    self._publish()
                    next_pub = max(next_pub + 1.0 / SNAPSHOT_HZ, now)
            # each wake costs tens of microseconds of CPU here, whatever it does: wake for
            # the next snapshot and step what is due in one go, or at once for a pendant
            # command (press-to-motion does not wait for the period)
            # (and at least every WAKE_SIM_S of simulated time: a fast clock must not
            # run half a second between two looks at the pendant)
            period = min(next_pub - time.monotonic(), WAKE_SIM_S / scale)
            self._wake.wait(max(0.0, period))
            self._wake.clear()

    # -- the modes as they are now -----------------------------------------------------
    @property
    def modes(self) -> list:
        """The crane's modes at its present cable lengths (they follow hoisting)."""
        return self.follower.modes

    def cable_lengths(self) -> tuple[float, float]:
        return float(self.sim.dp[4]), float(self.sim.dp[5])

    def current_config(self) -> CraneConfig:
        """The configuration with the cable lengths the crane has now."""
        return at_lengths(self.config, self.cable_lengths())

    def _follow_modes(self) -> None:
        still = all(self.channels[ch].idle for ch in SHAPER_AXES["hoist"])
        if self.follower.update(*self.cable_lengths(), still):
            f = self.follower
            self.bus.publish(
                ModesChanged(tuple(m.frequency_hz for m in f.modes), f.lengths, f.exact)
            )
            if f.exact:  # the hoists stopped at new lengths: retune the follow shapers
                self._retune |= {a for a, on in self.follow.items() if on}
        if not still:
            self._last_hoisting = self.sim_time
        # schedule while the hoists move and for one shaper length after: the taps of
        # the inputs still in the shaper's window met the modes as they were then
        if self.sim_time - self._last_hoisting <= max(self._scheduled_s, 0.0):
            self._schedule_follow()
        else:
            self._mode_hist.clear()
            self._moment_ref.clear()
            self._delay_hist.clear()
            self._scheduled_s = 0.0
        for axis in sorted(self._retune):
            if self.axis_idle(axis):  # a shaper is swapped at rest only
                self._retune.discard(axis)
                self._install_follow(axis)

    def _schedule_follow(self) -> None:
        """While hoisting: length scheduling, 30 times a second. Each follow axis of a
        per-mode type gets the taps of app.follow.phase_taps from the modes' frequency
        history (the map at the cable lengths the crane had): every impulse in its own
        mode's phase. The shaper's history is kept, so the axis never jumps or creeps.
        A whole-design type (SI, SMA, UM-MV) stays as it is until the hoists stop."""
        if not self.follower.has_map:
            return
        now = self.follower.modes_at(*self.cable_lengths())
        for axis in ("trolley", "bridge"):
            kind = self.follow_kind[axis]
            if not self.follow[axis] or not per_mode(kind):
                continue
            mine = select_axis_modes(now, axis)
            hist = self._mode_hist.setdefault(axis, deque(maxlen=int(HISTORY_S * SNAPSHOT_HZ)))
            if hist and len(hist[-1][1]) != len(mine):
                hist.clear()  # a mode appeared or vanished: start the history again
            hist.append((self.sim_time, [m.frequency_hz * np.sqrt(1 - m.damping_ratio**2)
                                         for m in mine]))  # fmt: skip
            if self.axis_idle(axis) and self._snap_seq % IDLE_RETUNE_EVERY:
                continue  # nothing in its shaper: fresh taps matter only for a new press
            t = np.array([h[0] for h in hist])
            f = np.array([h[1] for h in hist])
            seq = self._distance_kept(
                axis, kind, phase_taps(kind, t, f, [m.damping_ratio for m in mine])
            )
            self._scheduled_s = max(self._scheduled_s, seq.duration)
            self._seqs[axis] = seq
            for ch in SHAPER_AXES[axis]:
                self.channels[ch].retune(seq)
            label = f"follow:{kind} length-scheduled while hoisting"
            if self.labels[axis] != label:  # say so once, not 30 times a second
                self.labels[axis] = label
                self._publish_shaper(axis)

    def _distance_kept(self, axis: str, kind: str, seq: ImpulseSequence) -> ImpulseSequence:
        """The taps delayed to one first moment M for the whole move. A velocity change
        leaves the shaper late by the taps' moment sum(A_k D_k); changes met by different
        moments travel a different distance than commanded (4 % on a fixed step while
        hoisting). M is chosen while the axis is idle (nothing in flight): the present
        moment when the cables shorten (moments only shrink), else the moment at the
        longest cables (lowering makes them grow). The extra delay belongs to an input:
        each tap takes the one recorded when its input was issued, so all impulses of
        one input keep their phases."""
        m = float(seq.amplitudes @ seq.times)
        idle = self.axis_idle(axis)
        if axis not in self._moment_ref or idle:
            ref = m
            if self.sim.dv[4] > 0 or self.sim.dv[5] > 0:  # lowering: moments grow
                longest = self.config.limits.cable_max
                ms = select_axis_modes(self.follower.modes_at(longest, longest), axis)
                worst = design_shaper(kind, [TargetMode(x.frequency_hz, x.damping_ratio)
                                             for x in ms])  # fmt: skip
                ref = max(m, float(worst.amplitudes @ worst.times))
            self._moment_ref[axis] = ref
        hist = self._delay_hist.setdefault(axis, deque(maxlen=int(HISTORY_S * SNAPSHOT_HZ)))
        # the taps' moment belongs to inputs about one moment old; an input issued now
        # meets the modes a moment ahead: extrapolate along the recent trend
        recent = [(t, mm) for t, mm, _ in hist if t >= self.sim_time - 0.5]
        slope = 0.0
        if len(recent) >= 2 and recent[-1][0] > recent[0][0]:
            slope = (m - recent[0][1]) / (self.sim_time - recent[0][0])
        ahead = m + slope * m
        hist.append((self.sim_time, m, max(0.0, self._moment_ref[axis] - ahead)))
        if hist[-1][2] <= 1e-9 and all(d <= 1e-9 for _, _, d in hist):
            return seq
        ht, _, hd = np.array(hist).T
        delays = seq.times + np.interp(self.sim_time - seq.times, ht, hd)
        amps = seq.amplitudes
        if delays[0] > 1e-9:  # a sequence starts at 0: an empty impulse there
            delays, amps = np.concatenate([[0.0], delays]), np.concatenate([[0.0], amps])
        if np.any(np.diff(delays) <= 0):  # the delay grows far slower than time: never
            return seq
        return ImpulseSequence(delays, amps)

    def follow_shaper(self, axis: str, kind: str = "zv") -> dict:
        """Let the axis shaper follow the crane again: a shaper of this type at the
        axis' modes now, redesigned as they change."""
        if axis not in ("bridge", "trolley"):
            raise ValueError(f"axis: only the bridge and trolley shapers follow, not {axis!r}")
        shaper_type(kind)  # ValueError names the types
        if not per_mode(kind):  # one design over all modes: seconds, not for the live lock
            raise ValueError(f"follow:{kind} cannot follow live: only per-mode types do "
                             f"(zv, zvd, zvdd, ei, ei2, ei3, umzv); install a {kind} design, "
                             "it stays fixed")  # fmt: skip
        with self._lock:
            if not self.axis_idle(axis):
                raise ConflictError(f"the {axis} axis is moving; change its shaper at rest")
            self._install_follow(axis, kind)  # validated whole before it is applied
            self.follow[axis] = True
            return self.shaper(axis)

    def _install_follow(self, axis: str, kind: str | None = None) -> None:
        kind = kind or self.follow_kind[axis]
        targets = [TargetMode(m.frequency_hz, m.damping_ratio)
                   for m in select_axis_modes(self.follower.modes, axis)]  # fmt: skip
        if not targets:
            return
        seq = design_shaper(kind, targets)
        check_live_shaper(seq)
        self.follow_kind[axis] = kind
        self._seqs[axis], self.labels[axis] = seq, to_spec(kind, targets)
        for ch in SHAPER_AXES[axis]:
            self.channels[ch].set_shaper(seq, self.shaping[axis])
        self.pendant.log("runtime", "shaper", axis=axis, detail=f"follow {self.labels[axis]}")
        self._publish_shaper(axis)

    # -- snapshots ---------------------------------------------------------------------
    def _publish(self) -> None:
        self._follow_modes()
        snap = self._make_snapshot()
        self._snapshot = snap
        self._snap_seq += 1
        self.history.append(
            (
                snap.time,
                *[snap.angles_deg[k] for k in ("phi_1", "phi_2", "theta_1", "theta_2")],
                *[snap.axes[k]["velocity"] for k in CHANNELS],
            )
        )

    def snapshot(self) -> Snapshot:
        # no lock: the snapshot is replaced whole and is immutable, so readers (REST,
        # the scene) never wait for the physics thread
        return self._snapshot

    @property
    def snapshot_seq(self) -> int:
        return self._snap_seq

    def hook_angles(self) -> tuple[float, float, float, float]:
        """(phi_1, phi_2, theta_1, theta_2) in radians, now (physics thread or locked)."""
        a = self.sim.pose().angles
        return float(a["phi_1"]), float(a["phi_2"]), float(a["theta_1"]), float(a["theta_2"])

    def _make_snapshot(self) -> Snapshot:
        sim = self.sim
        pose = sim.pose()
        h1, h2 = pose.hooks
        top1, top2 = pose.tops
        blind = self.trial is not None and self.trial.blind  # operators must not learn it
        axes = {}
        for name, ch in self.channels.items():
            axes[name] = {
                "position": ch.state()[0],
                "velocity": ch.state()[1],
                "shaping": None if blind else ch.shaping,
                # where it stops if let go now (a shaped axis coasts on for seconds);
                # not during study trials: the thesis' operators had no such aid, and a
                # long coast would tell a blind operator that shaping is on
                "stop_at": None if self.trial is not None else ch.predicted_stop(),
            }
        return Snapshot(
            time=self.sim_time,
            status=self.fault or sim.status,
            paused=self.paused,
            time_scale=self.time_scale,
            axes=axes,
            hooks={"hook1": h1.tolist(), "hook2": h2.tolist()},
            trolleys={"trolley1": top1.tolist(), "trolley2": top2.tolist()},
            payload={"com": pose.com.tolist(), "quat": sim.y[3:7].tolist()},
            laser=[[float(m[0]), float(m[1])] for m in pose.marks],
            angles_deg={k: float(np.degrees(v)) for k, v in pose.angles.items()},
            tensions_n=sim.tensions.tolist(),
            constraint_drift_m=float(sim.drift),
            pendant=self.pendant.state(),
            estop=self.pendant.estop,
            modes_hz=[m.frequency_hz for m in self.modes],
        )
