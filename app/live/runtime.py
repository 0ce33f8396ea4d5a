"""The live crane's owner: plant, drive channels, shapers, pendant and leases, and its
one face. Every surface (viser, REST, the websocket, the study and identification
runners, the CLI) drives the crane through these methods and reads it through typed
values: `state()` (built from the present state, so a read after a write sees it),
`snapshot()` (the last 30 Hz one), `shaper()`, `drive()`, `modes_state()`. Changes are
told as typed events (app.live.events). Nothing outside app/live touches the parts:
the simulator, servos, channels, pendant, mode follower, history or the lock are
private (tests/test_architecture.py walks the code for it).

The parts live in their own files and are mixed in: app.live.physics (the thread and
the stepping), app.live.follow_live (shapers that follow the modes), app.live.trial_face
(a study trial's lock, its condition and its motion record's rows).
"""

from __future__ import annotations

import contextlib
import copy
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from app.design.follow import at_lengths
from app.design.modes import design_targets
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
from app.live.follow_live import LiveFollow
from app.live.limits import (
    MAX_BATCH,
    MAX_STEP_S,
    OBSERVE_S,
    RATE_HZ_RANGE,
    SNAPSHOT_HZ,
    STEP_MAX_M,
    check_step,
)
from app.live.mode_follow import ModeFollower
from app.live.pendant import (
    ESTOP_REFUSAL,
    Pendant,
    PendantEvent,
    check_direction,
    check_lease,
    drive_axes,
)
from app.live.pendant import MODES as PENDANT_MODES
from app.live.physics import PhysicsLoop
from app.live.snapshot import (
    COLUMN,
    HISTORY_COLUMNS,
    AxisState,
    Hooks,
    Payload,
    PendantState,
    ShaperState,
    Snapshot,
    Trolleys,
    history_row,
)
from app.live.trial_face import TrialFace
from app.live.trial_lock import ConflictError, TrialLockedError
from plant import (
    CraneConfig,
    Mode,
    ModeMap,
    Simulator,
    bcb_steps,
    modes,
    nominal,
    select_axis_modes,
)
from plant.drives import crane_servos
from shapers import (
    MAX_DURATION_S,
    MAX_SPEC_IMPULSES,
    ImpulseSequence,
    check_size,
    design_shaper,
    spec_design,
    to_spec,
)

__all__ = [
    "CHANNELS",
    "COLUMN",
    "DRIVE_INDEX",
    "HISTORY_COLUMNS",
    "SNAPSHOT_HZ",
    "ConflictError",
    "DriveState",
    "ModesState",
    "Runtime",
    "TrialLockedError",
]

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
LIVE_HISTORY_S = 120.0  # the live plots' record (the Drive tab exports the last 60 s)
REACH_MAX = 0.5  # |sep - L| / (L1 + L2): about 30 degrees of cable tilt at most
# the separation guard (app.live.chain) brakes trolleys and hoists together, before the
# four-bar runs out of reach: their places in CHANNELS
GUARDED = np.array([CHANNELS.index(n) for n in ("trolley_1", "trolley_2", "hoist_1", "hoist_2")])

# What a live axis shaper may be (issue 13): the physics thread convolves it every step.
MAX_LIVE_IMPULSES = MAX_SPEC_IMPULSES
MAX_LIVE_DURATION_S = MAX_DURATION_S


def default_shapers(
    c: CraneConfig, ms: list[Mode] | None = None
) -> dict[str, tuple[ImpulseSequence, str]]:
    """ZV at the trolley mode; convolved ZV over the bridge modes (c's modal analysis,
    or the modes ms already found for it)."""
    ms = modes(c) if ms is None else ms
    out = {"hoist": (ImpulseSequence.impulse(), "none")}
    for axis in ("trolley", "bridge"):
        targets = design_targets(select_axis_modes(ms, axis))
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


@dataclass(frozen=True)
class ModesState:
    """The modes at the cable lengths the crane has now (they follow hoisting)."""

    modes: tuple[Mode, ...]
    cable_lengths: tuple[float, float]
    exact: bool  # a modal analysis at these lengths; False while hoisting (the map)
    map_ready: bool  # the interpolant over cable lengths is built

    def to_dict(self) -> dict:
        return {"modes": [m.to_dict() for m in self.modes],
                "cable_lengths": list(self.cable_lengths), "exact": self.exact,
                "map_ready": self.map_ready}  # fmt: skip


@dataclass
class _Crane:
    """Everything that one configuration builds; swapped in whole or not at all."""

    config: CraneConfig
    sim: Simulator
    modes: list
    servos: dict
    channels: dict
    defaults: dict  # axis -> (sequence, spec) from this configuration's modes


MAX_MOVE_M = 20.0  # a move_by's distance at most: past the longest runway
START_TOLERANCE_M = 0.05  # a real crane's trial starts this close to the course's start


def _check_at_start(dp: np.ndarray, c: CraneConfig) -> None:
    """A simulated trial puts the crane at the course's start; a real one (a crane behind
    OPC UA) must have been driven there: ConflictError says where to."""
    x, y = float(dp[0]), float(0.5 * (dp[2] + dp[3]))
    if abs(x - c.start_x) > START_TOLERANCE_M or abs(y - c.start_y) > START_TOLERANCE_M:
        raise ConflictError(
            f"this crane is not simulated: drive it to the course's start first (bridge "
            f"{c.start_x:.2f} m, trolleys' middle {c.start_y:.2f} m; it is at {x:.2f}, {y:.2f})"
        )


class Runtime(PhysicsLoop, LiveFollow, TrialFace):
    """The live crane. rate_hz physics steps per second of wall clock; `clock` is the
    wall clock the pendant's leases run on (tests give their own)."""

    CHANNELS = CHANNELS
    SHAPER_AXES = SHAPER_AXES
    GUARDED = GUARDED

    def __init__(
        self,
        config: CraneConfig | None = None,
        rate_hz: float = 1000.0,
        build_mode_map: Callable[[CraneConfig], ModeMap] | None = None,
        clock: Callable[[], float] = time.monotonic,
        plant: Callable[[CraneConfig], object] | None = None,
    ) -> None:
        """build_mode_map: how to build a configuration's ModeMap (the server builds it
        in a child process); without one the modes follow hoisting by exact analyses.
        plant: what a configuration is stepped on (the simulator by default; a crane
        behind OPC UA offers the same surface, app.opcua.external_plant)."""
        lo, hi = RATE_HZ_RANGE
        if not lo <= rate_hz <= hi:
            raise ValueError(f"rate_hz must be within {lo:g}-{hi:g}")
        self._rate_hz = float(rate_hz)
        self._new_plant = plant or Simulator
        self._h = 1.0 / self._rate_hz
        self._lock = threading.RLock()
        self._stepped = threading.Condition(self._lock)  # told after each run of ticks
        self._sim_time = 0.0
        self._pendant = Pendant(sim_clock=lambda: self._sim_time, clock=clock)
        self._paused = False
        self._time_scale = 1.0  # simulated seconds per wall second (scripted runs go faster)
        self._overruns = 0
        self._cpu_share = 0.0  # physics thread CPU / wall time, measured while running
        self._steps = 0
        self._fault = ""
        # called from the physics thread every OBSERVE_S of simulated time (trials)
        self._observers: list[Callable[[Runtime], None]] = []
        # (t, bridge, trolley 1 acceleration) per step while a list (the drives as executed)
        self._accel_log: list[tuple[float, float, float]] | None = None
        self._observe_every = max(1, int(round(OBSERVE_S * self._rate_hz)))
        self._thread: threading.Thread | None = None
        self._running = False
        self._snapshot: Snapshot | None = None
        self._snap_seq = 0
        self._history: deque = deque(maxlen=int(LIVE_HISTORY_S * SNAPSHOT_HZ))
        self._labels: dict[str, str] = {}
        self._seqs: dict[str, ImpulseSequence] = {}
        self._shaping: dict[str, bool] = {"bridge": True, "trolley": True, "hoist": True}
        self._follow_init()
        self._bus = EventBus()
        self._trial: TrialChanged | None = None  # the trial loaded, if any (blind or not)
        self._pendant.on_change = self._pendant_changed
        self._acc = np.zeros((MAX_BATCH, 6))  # a batch's drive accelerations
        self._wake = threading.Event()  # set by a pendant command: step now, not later
        self._pendant.on_command = self._wake.set
        self._follower = ModeFollower(build_mode_map)
        self._install(self._build(config or nominal()), keep_shapers=False)
        # compile the drive chain (or load it from numba's cache) now, not in the first
        # live batch: a cold cache takes seconds, and the batch runs under the lock
        chans = [self._channels[n] for n in CHANNELS]
        run_ticks(chans, np.zeros(len(CHANNELS), np.int64), self._sim.dp, self._sim.dv,
                  self._h, self._guard, GUARDED, self._acc[:0])  # fmt: skip
        chans[0].predicted_stop(compiled=True)

    # -- the parts' hooks (app.live.physics, app.live.follow_live) ------------------------
    _conflict = ConflictError
    _check_live_shaper = staticmethod(check_live_shaper)
    _modes_event = ModesChanged

    @staticmethod
    def _fault_event(why: str) -> FaultChanged:
        return FaultChanged(why)

    # -- read-only facts --------------------------------------------------------------
    @property
    def config(self) -> CraneConfig:
        return self._config

    @property
    def sim_time(self) -> float:
        return self._sim_time

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def time_scale(self) -> float:
        return self._time_scale

    @property
    def fault(self) -> str:
        return self._fault

    @property
    def trial(self) -> TrialChanged | None:
        """The trial loaded, if any (immutable)."""
        return self._trial

    @property
    def blind(self) -> bool:
        return self._trial is not None and self._trial.blind

    @property
    def shaping(self) -> dict[str, bool]:
        """Shaping on/off per pendant axis (a copy)."""
        return dict(self._shaping)

    @property
    def rate_hz(self) -> float:
        return self._rate_hz

    @property
    def overruns(self) -> int:
        return self._overruns

    @property
    def cpu_share(self) -> float:
        return self._cpu_share

    @property
    def steps(self) -> int:
        return self._steps

    # -- events ----------------------------------------------------------------------
    def subscribe(self, fn: Callable) -> Callable[[], None]:
        """Typed events (app.live.events) of every state change; returns unsubscribe."""
        return self._bus.subscribe(fn)

    def subscribe_pendant(self, fn: Callable[[PendantEvent], None]) -> Callable[[], None]:
        """Every pendant log entry (press, release, ...) as it happens; returns unsubscribe."""
        self._pendant.listeners.append(fn)

        def unsubscribe() -> None:
            if fn in self._pendant.listeners:
                self._pendant.listeners.remove(fn)

        return unsubscribe

    def log(self, source: str, action: str, **kw: object) -> None:
        """Add an entry to the pendant's event log (trials store it with the trial)."""
        self._pendant.log(source, action, **kw)

    def pendant_log_length(self) -> int:
        """Entries ever logged (the number the next one gets)."""
        return self._pendant.events.total

    def pendant_log(self, start: int = 0) -> list[PendantEvent]:
        """The pendant's log from entry `start` on, as far as the ring still keeps it."""
        return self._pendant.events.since(start)[1]

    def pendant_events(self, start: int = 0) -> tuple[int, list[PendantEvent]]:
        """(number of the first entry returned, the entries from `start` on still kept)."""
        return self._pendant.events.since(start)

    def _pendant_changed(self, what: str) -> None:
        p = self._pendant
        if what == "estop":
            self._bus.publish(EStopChanged(p.estop))
        else:
            self._bus.publish(PendantChanged(p.mode, p.step_x, p.step_y))

    def _publish_config(self) -> None:
        self._bus.publish(
            ConfigChanged(self._config.to_dict(), tuple(m.frequency_hz for m in self.modes))
        )

    def _publish_shaper(self, axis: str) -> None:
        seq = self._seqs[axis]
        self._bus.publish(
            ShaperChanged(axis, self._labels[axis], self._shaping[axis], seq.n, seq.duration)
        )

    # -- the pendant: every surface's buttons come here --------------------------------
    def press(
        self,
        axis: str,
        direction: int,
        unit: int | str = "both",
        source: str = "rest",
        hold_s: float | None = None,
    ) -> bool:
        """Hold an axis for a lease of hold_s wall-clock seconds (REST_LEASE_S by
        default; a step in fixed-step mode). False if refused (e-stop latched)."""
        if self._pendant.mode == "step":
            check_lease(hold_s)  # the same input refused the same way in either mode
            return self.step(axis, direction, unit, source)
        return self._pendant.press(axis, direction, unit, source, hold_s=hold_s)

    def tick(self, axis: str, direction: int, unit: int | str, source: str) -> None:
        """A viser hold tick: the first presses, the rest renew (a gap is the release)."""
        self._pendant.tick(axis, direction, unit, source)

    def click(self, axis: str, direction: int, unit: int | str, source: str) -> bool:
        """A viser button's click (it comes at pointer-up): a fixed step in fixed-step
        mode; in hold mode the hand let go, so its hold ends now."""
        if self._pendant.mode != "step":
            self._pendant.button_up(axis, direction, unit, source)
            return False
        return self.step(axis, direction, unit, source)

    def step(
        self, axis: str, direction: int, unit: int | str = "both", source: str = "rest"
    ) -> bool:
        """Queue a fixed-step BCB move of the set distance. False if refused: e-stop
        latched, hold-to-run mode, a step already waiting on the axis, or a step that
        would end outside the travel (step_refusal says which, and the log has it)."""
        with self._lock:
            why = self.step_refusal(axis, direction, unit)
            if why is not None and why != ESTOP_REFUSAL:  # the pendant logs that one
                self._pendant.log(source, "refused", axis=axis, direction=int(direction),
                                  unit=str(unit), detail=why)  # fmt: skip
                return False
            return self._pendant.step(axis, direction, unit, source)

    def move_by(self, axis: str, direction: int, distance: float, source: str) -> bool:
        """A BCB move of exactly `distance` (m) on the axis at its limits, in either
        pendant mode: the physics thread plans it in simulated time, so where it ends
        does not hang on when another thread gets to run (a hold released from a
        thread lands wherever the clock had got to: at 16x, 5 cm per 10 ms late).
        For a procedure that drives the crane (identification); False if refused."""
        channels = drive_axes(axis, "both")
        direction = check_direction(direction)
        if not (isinstance(distance, int | float) and 0 < distance <= MAX_MOVE_M):
            raise ValueError(f"distance: a move of 0-{MAX_MOVE_M:g} m, got {distance!r}")
        with self._lock:
            for name in channels:
                ch = self._channels[name]
                if not ch.idle:
                    raise ConflictError(f"a move by distance starts at rest ({name} moves)")
                why = _outside_travel(name, ch, direction * distance)
                if why:
                    raise ConflictError(why)
            return self._pendant.step(axis, direction, "both", source, distance=float(distance))

    def step_refusal(self, axis: str, direction: int, unit: int | str = "both") -> str | None:
        """Why a fixed step would be refused now (None: it would be taken). Bounded:
        at most one step waits per axis behind the one that runs."""
        channels = drive_axes(axis, unit)
        direction = check_direction(direction)
        with self._lock:
            p = self._pendant
            if p.estop:
                return ESTOP_REFUSAL
            if p.mode != "step":
                return "fixed steps are taken in fixed-step mode only (the pendant holds)"
            for name in channels:
                ch = self._channels[name]
                if ch.steps_waiting + p.waiting(name) >= 1:
                    return f"a step already waits on {name}: at most one behind the running one"
                why = _outside_travel(name, ch, direction * p.step_distance(name))
                if why:
                    return why
        return None

    def release(
        self, axis: str | None = None, unit: int | str = "both", source: str | None = None
    ) -> None:
        """Release holds: one axis (from one source, or all), or everything."""
        self._pendant.release(axis, unit, source)

    def renew(self, source: str) -> None:
        """The source is alive: every hold it has gets its full lease again."""
        self._pendant.renew(source)

    def transport_alive(self, *kinds: str, now: bool = True) -> None:
        """The event loop that carries these sources' renewals (ws, rest) runs on time
        (now=False: it is watched, not yet seen on time): their leases then lapse on the
        client's silence, not on a server stall (app.api.loop_watch)."""
        self._pendant.transport_alive(*kinds, now=now)

    def held_by(self, *kinds: str) -> bool:
        """A hold from a source of these kinds (ws, rest) is in force."""
        return self._pendant.held_by(*kinds)

    def disconnect(self, source: str) -> None:
        """A client went away: its holds go (dead man)."""
        self._pendant.disconnect(source)

    def emergency_stop(self, source: str = "rest") -> None:
        """Stop every axis at full deceleration, bypassing the shapers; latches."""
        self._pendant.emergency_stop(source)

    def reset_estop(self, source: str = "rest") -> None:
        """Unlatch the e-stop (the crane stays where it stopped)."""
        self._pendant.reset(source)

    def set_pendant_mode(self, mode: str, source: str = "rest") -> None:
        """hold (hold-to-run) or step (fixed-step); ValueError names the modes."""
        with self._lock:
            self._locked("pendant_mode")
            self._pendant.set_mode(mode, source)

    def set_steps(
        self, step_x: float | None = None, step_y: float | None = None, source: str = "rest",
        step_z: float | None = None,
    ) -> None:  # fmt: skip
        """The fixed-step distances, m (app.live.limits: bridge, trolleys, hoists); all
        checked before any changes."""
        given = {"step_x": step_x, "step_y": step_y, "step_z": step_z}
        with self._lock:
            self._locked(next((k for k, v in given.items() if v is not None), "steps"))
            self._pendant.set_steps(step_x=step_x, step_y=step_y, step_z=step_z)

    def pendant_state(self) -> PendantState:
        return self._pendant.state()

    # -- configuration: built whole on a candidate, swapped in only on success ----------
    def _build(self, c: CraneConfig) -> _Crane:
        """Everything a configuration needs, checked: ValueError names what is wrong."""
        try:
            with np.errstate(all="raise"):
                sim = self._new_plant(c)
                ms = modes(c)
        except (ValueError, FloatingPointError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise ValueError(f"config: this crane has no sound equilibrium ({exc})") from None
        freqs = np.array([m.frequency_hz for m in ms], float)
        if not (np.all(np.isfinite(freqs)) and np.all(freqs > 0)):
            raise ValueError("config: the modal analysis of this crane is not finite")
        if not (np.all(np.isfinite(sim.tensions)) and np.all(sim.tensions > 0)):
            raise ValueError("config: a cable would be slack at rest")
        if isinstance(sim, Simulator):  # one step at rest must stay at rest (no fault)
            trial = copy.deepcopy(sim)
            if trial.step(np.zeros(6), self._h) != "ok" or not np.all(np.isfinite(trial.y)):
                raise ValueError("config: the simulation of this crane faults at rest")
        servos = crane_servos(c, sim.dp)
        self._dry_run(servos)
        channels = {n: AxisChannel(n, servos[n], self._h, self._drive_state(i), i)
                    for n, i in DRIVE_INDEX.items()}  # fmt: skip
        return _Crane(c, sim, ms, servos, channels, default_shapers(c, ms))

    def _dry_run(self, servos: dict) -> None:
        """The longest fixed step each drive may be asked for, planned before the
        configuration is accepted: its profile must be finite and of bounded length."""
        p = self._pendant
        for name, servo in servos.items():
            longest = STEP_MAX_M["step_x" if name == "bridge" else "step_y"]
            dist = p.step_z if name.startswith("hoist") else longest
            field = "hoist_speed" if name.startswith("hoist") else "max_velocity"
            seconds = dist / servo.max_velocity + servo.max_velocity / servo.max_accel
            if not np.isfinite(seconds) or seconds > MAX_STEP_S:
                raise ValueError(f"{field}: a {dist:g} m step would take {seconds:.3g} s "
                                 f"(at most {MAX_STEP_S:g} s)")  # fmt: skip
            times, jumps = bcb_steps(dist, servo.max_accel, servo.max_velocity)  # the plan
            if not (times.size and np.all(np.isfinite(times)) and np.all(np.isfinite(jumps))):
                raise ValueError(f"{field}: the drive cannot plan a {dist:g} m step")

    def _install(self, crane: _Crane, keep_shapers: bool) -> None:
        self._config, self._sim = crane.config, crane.sim
        self._follower.reset(crane.config, crane.modes)
        self._servos, self._channels = crane.servos, crane.channels
        lim = crane.config.limits
        self._guard = np.array([lim.min_trolley_separation, crane.config.payload_length,
                                REACH_MAX])  # fmt: skip
        if not keep_shapers:
            for axis, (seq, label) in crane.defaults.items():
                self._seqs[axis], self._labels[axis] = seq, label
                self._follow[axis] = axis != "hoist"
        self._retune.clear()
        self._scheduled.clear()
        for axis, seq in self._seqs.items():
            for ch in SHAPER_AXES[axis]:
                self._channels[ch].set_shaper(seq, self._shaping[axis])
        was = self._fault
        self._fault = ""
        self._publish()
        self._publish_config()
        for axis in SHAPER_AXES:
            self._publish_shaper(axis)
        if was:
            self._bus.publish(FaultChanged("ok"))

    def _drive_state(self, i: int) -> Callable[[], tuple[float, float]]:
        """(position, velocity) of drive i, read from the simulator: its one owner."""

        def state() -> tuple[float, float]:
            v = float(self._sim.dv[i])
            return float(self._sim.dp[i]), (0.0 if abs(v) < 1e-12 else v)

        return state

    def _at(self, c: CraneConfig) -> CraneConfig:
        mid = (self._sim.dp[0], 0.5 * (self._sim.dp[2] + self._sim.dp[3]))
        return c.replace(start_x=float(mid[0]), start_y=float(mid[1]))

    def set_config(self, c: CraneConfig) -> None:
        """Swap the configuration at rest (at the present bridge and trolley midpoint).
        Refused (ConflictError, ValueError) it leaves everything as it was."""
        with self._lock:
            if not self.at_rest():
                raise ConflictError("configuration changes need the crane at rest")
            self._locked("config")
            crane = self._build(self._at(c))  # a study's blind outlives it: end_study ends it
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
        name: str = "trial",
    ) -> None:
        """One study trial: a fresh crane hanging at rest at c's start, its shapers on or
        off, the pendant mode and fixed steps (bridge leg, trolley leg); validated whole,
        then applied at once. From here until the trial ends or is aborted the
        condition is locked (TrialLockedError names the field a change would touch)."""
        for seq, _ in shapers.values():
            check_live_shaper(seq)
        if pendant_mode not in PENDANT_MODES:
            raise ValueError(f"pendant_mode: one of {PENDANT_MODES}, got {pendant_mode!r}")
        check_step("step_x", step_x)
        if step_y is not None:
            check_step("step_y", step_y)
        with self._lock:
            if not self.at_rest():
                raise ConflictError("a trial is loaded with the crane at rest")
            self._locked("trial")
            crane = self._build(c)  # everything checked: from here on nothing can refuse
            if not isinstance(crane.sim, Simulator):
                _check_at_start(crane.sim.dp, c)
            self._pendant.release()
            self._pendant.set_steps(step_x=step_x, step_y=step_y)
            self._pendant.set_mode(pendant_mode, source="study")
            for axis, (seq, label) in shapers.items():
                self._seqs[axis], self._labels[axis] = seq, label
                self._shaping[axis] = shaped
                self._follow[axis] = False  # the protocol's shapers, as the study defines
            self._trial = TrialChanged("loaded", blind, "shaped" if shaped else "unshaped",
                                       str(name))  # fmt: skip
            self._install(crane, keep_shapers=True)  # its snapshot already knows "blind"
            self._bus.publish(self._trial)

    def identification_state(self, state: str, message: str) -> None:
        """An identification run reports its state (every surface shows it)."""
        self._bus.publish(IdentificationChanged(state, message))

    def reset(self) -> None:
        """Back to the configured start, hanging at rest; clears faults and e-stop."""
        with self._lock:
            self._locked("reset")
            self._pendant.release()
            self._pendant.reset(source="runtime")
            self._install(self._build(self._config), keep_shapers=True)

    def steady(self) -> None:
        """Put the payload at rest under the present drive positions, as a rigger steadies
        a load (an undamped crane would swing for ever). Needs the drives at rest."""
        with self._lock:
            if not self.at_rest():
                raise ConflictError("steadying the load needs the drives at rest")
            if not isinstance(self._sim, Simulator):
                raise ConflictError("a real crane's load is steadied by hand, not from here")
            self._locked("steady")
            dp = self._sim.dp
            here = self._config.replace(
                start_x=float(dp[0]),
                start_y=float(0.5 * (dp[2] + dp[3])),
                trolley_separation=float(dp[3] - dp[2]),
                cable_length_1=float(dp[4]),
                cable_length_2=float(dp[5]),
            )
            self._sim = Simulator(here)  # the channels read their drives from it
            self._pendant.log("runtime", "steady")
            self._publish()

    def at_rest(self) -> bool:
        """Nothing moves, and no step waits to start (the physics takes it next batch).
        Under the owner's lock: a batch takes a step from the pendant, then queues it on
        its channel; read between the two, the crane would look at rest."""
        with self._lock:
            idle = all(ch.idle for ch in self._channels.values())
            return idle and not self._pendant.steps_pending()

    def axis_idle(self, axis: str) -> bool:
        """The pendant axis (bridge, trolley, hoist) is at rest with nothing pending."""
        return all(self._channels[ch].idle for ch in SHAPER_AXES[axis])

    def moving(self) -> bool:
        return any(ch.state()[1] != 0.0 for ch in self._channels.values())

    def drive(self, channel: str) -> DriveState:
        """One drive channel's position, velocity and limits (a copy)."""
        ch = self._channels[channel]
        s = ch.servo
        x, v = ch.state()
        return DriveState(x, v, s.lower, s.upper, s.max_velocity, s.max_accel, ch.limited)

    def pose(self):
        """Hooks, cable tops, laser marks and angles now (plant.geometry.Pose)."""
        return self._sim.pose()

    def payload_state(self) -> np.ndarray:
        """The payload body's state vector now (position, quaternion, rates): a copy."""
        return np.array(self._sim.y, float)

    def tensions(self) -> np.ndarray:
        """Cable tensions now, N (a copy)."""
        return np.array(self._sim.tensions, float)

    @property
    def status(self) -> str:
        return self._fault or self._sim.status

    # -- observers and recordings --------------------------------------------------------
    def add_observer(self, fn: Callable[[Runtime], None]) -> None:
        """Call fn(runtime) from the physics thread every OBSERVE_S of simulated time."""
        with self._lock:
            if fn not in self._observers:
                self._observers.append(fn)

    def remove_observer(self, fn: Callable[[Runtime], None]) -> None:
        with self._lock:
            if fn in self._observers:
                self._observers.remove(fn)

    @contextlib.contextmanager
    def recording_accelerations(self) -> Iterator[list[tuple[float, float, float]]]:
        """Log (t, bridge, trolley 1 acceleration) of every physics step inside the block."""
        log: list[tuple[float, float, float]] = []
        with self._lock:
            self._accel_log = log
        try:
            yield log
        finally:
            with self._lock:
                self._accel_log = None

    # -- shapers -------------------------------------------------------------------
    def shaper(self, axis: str) -> dict:
        """The axis' shaper as its channels convolve it now (spec, on/off, impulses)."""
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        with self._lock:
            running = self._channels[SHAPER_AXES[axis][0]].shaper  # what the chain applies
            out = {
                "axis": axis,
                "enabled": self._shaping[axis],
                "label": self._labels[axis],
                "follow": self._follow[axis],  # retuned to the modes as the cables change
                "follow_type": self._follow_kind.get(axis) if self._follow[axis] else None,
                **running.to_dict(),
            }
        # the design, concrete: a spec that PUT back installs these impulses, or None
        # (impulses given as such, or a schedule between designs while hoisting)
        out["design"] = spec_design(out["label"])
        out["spec"] = out["label"] if out["design"] is not None else None
        return out

    def shaper_sequence(self, axis: str) -> ImpulseSequence:
        """The impulses the axis' channels convolve now."""
        with self._lock:
            return self._channels[SHAPER_AXES[axis][0]].shaper

    def set_shaper(
        self, axis: str, seq: ImpulseSequence | None, label: str | None, enabled: bool | None
    ) -> dict:
        """Install seq (labelled label) and/or switch shaping; validated before applying."""
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        if seq is not None:
            check_live_shaper(seq)
        with self._lock:
            self._locked(f"shapers.{axis}" if seq is not None else f"shaping.{axis}")
            if seq is not None:
                if not self.axis_idle(axis):
                    raise ConflictError(f"the {axis} axis is moving; change its shaper at rest")
                self._labels[axis] = label or "custom"
                self._seqs[axis] = seq
                self._follow[axis] = False  # the user's shaper stays as it is
                self._retune.discard(axis)
                self._scheduled.discard(axis)
            if enabled is not None:
                self._shaping[axis] = bool(enabled)
            for ch in SHAPER_AXES[axis]:
                if seq is not None:
                    self._channels[ch].set_shaper(seq, self._shaping[axis])
                else:
                    self._channels[ch].set_shaping(self._shaping[axis])
            self._pendant.log(
                "runtime",
                "shaper",
                axis=axis,
                detail=f"{self._labels[axis]} {'on' if self._shaping[axis] else 'off'}",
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
        config = self._config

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

    # -- the modes as they are now -----------------------------------------------------
    @property
    def modes(self) -> list:
        """The crane's modes at its present cable lengths (they follow hoisting)."""
        return self._follower.modes

    def modes_state(self) -> ModesState:
        f = self._follower
        return ModesState(tuple(f.modes), tuple(f.lengths), f.exact, f.has_map)

    def wait_for_mode_map(self, timeout: float) -> bool:
        """Block until the mode map over cable lengths is built; False on timeout."""
        return self._follower.wait_for_map(timeout)

    def cable_lengths(self) -> tuple[float, float]:
        return float(self._sim.dp[4]), float(self._sim.dp[5])

    def current_config(self) -> CraneConfig:
        """The configuration with the cable lengths the crane has now."""
        return at_lengths(self._config, self.cable_lengths())

    # -- state and snapshots --------------------------------------------------------------
    def _publish(self) -> None:
        self._follow_modes()
        snap = self._make_snapshot()
        self._snapshot = snap
        self._snap_seq += 1
        self._history.append(history_row(snap, CHANNELS))

    def state(self) -> Snapshot:
        """The crane as it is now, built from the owner's present state (not the last
        30 Hz snapshot): a read after any command sees that command."""
        with self._lock:
            return self._make_snapshot()

    def state_after(self, sim_time: float, timeout: float) -> Snapshot:
        """The crane once its physics has stepped past `sim_time` (a command's effect on
        the motion shows), or as it is after `timeout` s (a paused crane does not step)."""
        with self._stepped:
            self._stepped.wait_for(lambda: self._sim_time > sim_time, timeout)
            return self._make_snapshot()

    def snapshot(self) -> Snapshot:
        """The last published snapshot (30 Hz). No lock: it is replaced whole and is
        immutable, so readers (the scene, the stream) never wait for the physics."""
        return self._snapshot

    @property
    def snapshot_seq(self) -> int:
        return self._snap_seq

    def history(self, seconds: float | None = None) -> np.ndarray:
        """The live record (HISTORY_COLUMNS, one row per snapshot), its last `seconds`
        of simulated time (all of it by default): a copy."""
        rows = np.array(list(self._history), dtype=float).reshape(-1, len(HISTORY_COLUMNS))
        if seconds is not None and rows.shape[0]:
            rows = rows[rows[:, 0] >= rows[-1, 0] - seconds]
        return rows

    def hook_angles(self) -> tuple[float, float, float, float]:
        """(phi_1, phi_2, theta_1, theta_2) in radians, now (physics thread or locked)."""
        a = self._sim.pose().angles
        return float(a["phi_1"]), float(a["phi_2"]), float(a["theta_1"]), float(a["theta_2"])

    def _shaper_state(self, axis: str, blind: bool) -> ShaperState:
        if blind:  # operators must not learn the condition
            return ShaperState(None, None, None, None, None)
        seq = self._channels[SHAPER_AXES[axis][0]].shaper
        return ShaperState(self._labels[axis], self._shaping[axis], self._follow[axis],
                           seq.n, seq.duration)  # fmt: skip

    def _make_snapshot(self) -> Snapshot:
        sim = self._sim
        pose = sim.pose()
        h1, h2 = pose.hooks
        top1, top2 = pose.tops
        blind = self.blind
        axes = {}
        for name, ch in self._channels.items():
            x, v = ch.state()
            axes[name] = AxisState(
                position=x,
                velocity=v,
                shaping=None if blind else ch.shaping,
                # where it stops if let go now (a shaped axis coasts on for seconds);
                # not during study trials: the thesis' operators had no such aid, and a
                # long coast would tell a blind operator that shaping is on (so not in a
                # blind session at all)
                stop_at=None if self.trial_locked or blind else ch.predicted_stop(),
                steps_waiting=ch.steps_waiting + self._pendant.waiting(name),
            )
        m1, m2 = pose.marks
        return Snapshot(
            time=self._sim_time,
            status=self._fault or sim.status,
            paused=self._paused,
            time_scale=self._time_scale,
            axes=axes,
            shapers={a: self._shaper_state(a, blind) for a in SHAPER_AXES},
            hooks=Hooks(tuple(h1.tolist()), tuple(h2.tolist())),
            trolleys=Trolleys(tuple(top1.tolist()), tuple(top2.tolist())),
            payload=Payload(tuple(pose.com.tolist()), tuple(sim.y[3:7].tolist())),
            laser=((float(m1[0]), float(m1[1])), (float(m2[0]), float(m2[1]))),
            angles_deg={k: float(np.degrees(v)) for k, v in pose.angles.items()},
            tensions_n=(float(sim.tensions[0]), float(sim.tensions[1])),
            constraint_drift_m=float(sim.drift),
            pendant=self._pendant.state(),
            estop=self._pendant.estop,
            modes_hz=tuple(m.frequency_hz for m in self.modes),
            trial=None if self._trial is None else self._trial.state,
            blind=blind,
        )


def _outside_travel(name: str, ch: AxisChannel, offset: float) -> str:
    """Why a move of `offset` (m) from where the axis would stop leaves its travel ('' if
    it stays inside): one rule for fixed steps and moves by distance."""
    end = ch.predicted_stop() + offset
    lo, hi = ch.servo.lower, ch.servo.upper
    if lo - 1e-9 <= end <= hi + 1e-9:
        return ""
    return f"{name} would end at {end:.3f} m, outside its travel {lo:g}-{hi:g} m"
