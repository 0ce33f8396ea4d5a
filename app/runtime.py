"""The live runtime: owns plant, drive channels, shapers and pendant; steps physics
in its own thread at a fixed rate locked to the wall clock; publishes snapshots.

Callbacks from viser and FastAPI only post to the pendant or call the small
methods here (which take the lock); nothing else touches the simulator.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable

import numpy as np

from plant import CraneConfig, Simulator, axis_modes, modes, nominal
from plant.drives import crane_servos
from plant.geometry import cable_angles, payload_angles, quat_to_matrix
from shapers import ImpulseSequence, parse_spec

from .channels import AxisChannel
from .pendant import Pendant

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
HISTORY_S = 20.0
REACH_MAX = 0.5  # |sep - L| / (L1 + L2): about 30 degrees of cable tilt at most
SNAPSHOT_HZ = 30.0
OBSERVE_S = 0.02


class ConflictError(RuntimeError):
    """The request needs the crane at rest (or not faulted) and it is not."""


def default_shaper_specs(c: CraneConfig) -> dict[str, str]:
    """ZV at the trolley mode; convolved ZV over the bridge modes (from the modal analysis)."""
    (trolley,) = axis_modes(c, "trolley")
    bridge = axis_modes(c, "bridge")
    z = lambda m: f":{m.damping_ratio:.4f}" if m.damping_ratio > 0 else ""  # noqa: E731
    return {
        "trolley": f"zv:{trolley.frequency_hz:.4f}{z(trolley)}",
        "bridge": "*".join(f"zv:{m.frequency_hz:.4f}{z(m)}" for m in bridge) or "none",
        "hoist": "none",
    }


class Runtime:
    """The live crane. rate_hz physics steps per second of wall clock."""

    def __init__(self, config: CraneConfig | None = None, rate_hz: float = 1000.0) -> None:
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
        self._snapshot: dict = {}
        self._snap_seq = 0
        self.history: deque = deque(maxlen=int(HISTORY_S * SNAPSHOT_HZ))
        self.specs: dict[str, str] = {}
        self._seqs: dict[str, ImpulseSequence] = {}
        self.shaping: dict[str, bool] = {"bridge": True, "trolley": True, "hoist": True}
        self._load(config or nominal(), keep_shapers=False)

    # -- configuration ---------------------------------------------------------------
    def _load(
        self, c: CraneConfig, keep_shapers: bool, at: tuple[float, float] | None = None
    ) -> None:
        if at is not None:
            c = c.replace(start_x=at[0], start_y=at[1])
        self.config = c
        self.sim = Simulator(c)
        self.modes = modes(c)
        self.servos = crane_servos(c, self.sim.dp)
        self.channels = {n: AxisChannel(n, self.servos[n], self.h) for n in CHANNELS}
        if not keep_shapers:
            self.specs = default_shaper_specs(c)
            self._seqs = {axis: parse_spec(spec) for axis, spec in self.specs.items()}
        # the sequences themselves are kept: a spec may be a label ("custom") only
        for axis, seq in self._seqs.items():
            for ch in SHAPER_AXES[axis]:
                self.channels[ch].set_shaper(seq, self.shaping[axis])
        self.fault = ""
        self._publish()

    def set_config(self, c: CraneConfig) -> None:
        """Swap the configuration at rest (at the present bridge and trolley midpoint)."""
        with self._lock:
            if not self.at_rest():
                raise ConflictError("configuration changes need the crane at rest")
            mid = (self.sim.dp[0], 0.5 * (self.sim.dp[2] + self.sim.dp[3]))
            self._load(c, keep_shapers=False, at=mid)

    def reset(self) -> None:
        """Back to the configured start, hanging at rest; clears faults and e-stop."""
        with self._lock:
            self.pendant.holds.clear()
            self.pendant.reset(source="runtime")
            self._load(self.config, keep_shapers=True)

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
            self.sim = Simulator(here)
            for name, ch in self.channels.items():
                ch.servo.position = float(self.sim.dp[DRIVE_INDEX[name]])
                ch.servo.velocity = 0.0
            self.pendant._log("runtime", "steady")
            self._publish()

    def at_rest(self) -> bool:
        return all(ch.idle for ch in self.channels.values())

    # -- shapers -------------------------------------------------------------------
    def shaper(self, axis: str) -> dict:
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        seq = self.channels[SHAPER_AXES[axis][0]].shaper
        return {
            "axis": axis,
            "enabled": self.shaping[axis],
            "spec": self.specs[axis],
            **seq.to_dict(),
        }

    def set_shaper(
        self, axis: str, seq: ImpulseSequence | None, spec: str | None, enabled: bool | None
    ) -> dict:
        if axis not in SHAPER_AXES:
            raise KeyError(axis)
        with self._lock:
            if seq is not None:
                if not all(self.channels[ch].idle for ch in SHAPER_AXES[axis]):
                    raise ConflictError(f"the {axis} axis is moving; change its shaper at rest")
                if abs(seq.gain - 1.0) > 1e-9:
                    raise ValueError("a shaper for a live axis must have amplitudes summing to 1")
                self.specs[axis] = spec or "custom"
                self._seqs[axis] = seq
            if enabled is not None:
                self.shaping[axis] = bool(enabled)
            cur = seq or self.channels[SHAPER_AXES[axis][0]].shaper
            for ch in SHAPER_AXES[axis]:
                if seq is not None:
                    self.channels[ch].set_shaper(cur, self.shaping[axis])
                else:
                    self.channels[ch].set_shaping(self.shaping[axis])
            self.pendant._log(
                "runtime",
                "shaper",
                axis=axis,
                detail=f"{self.specs[axis]} {'on' if self.shaping[axis] else 'off'}",
            )
            return self.shaper(axis)

    def set_shaper_when_idle(
        self, axis: str, seq: ImpulseSequence, spec: str, enabled: bool
    ) -> bool:
        """set_shaper now if the axis is idle (True), else as soon as it stops (someone
        may still be driving it); a configuration swap before then cancels it."""
        config = self.config

        def when_idle(rt: Runtime) -> None:
            if rt.config is not config:
                rt.observers.remove(when_idle)
            elif all(rt.channels[ch].idle for ch in SHAPER_AXES[axis]):
                rt.observers.remove(when_idle)
                rt.set_shaper(axis, seq, spec, enabled)

        with self._lock:
            if all(self.channels[ch].idle for ch in SHAPER_AXES[axis]):
                self.set_shaper(axis, seq, spec, enabled)
                return True
            self.observers.append(when_idle)
            return False

    # -- stepping ---------------------------------------------------------------------
    def _tick(self) -> None:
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
        if self.fault:
            return
        acc = np.zeros(6)
        for name, ch in self.channels.items():
            d = 0 if self.pendant.estop else held.get(name, 0)
            a = ch.step(-d if name.startswith("hoist") else d)  # hoist up = shorter cable
            acc[DRIVE_INDEX[name]] = a
        acc[1] = acc[0]  # one rigid bridge: both ends move together
        self._guard_separation(acc)
        if self.accel_log is not None:
            self.accel_log.append((self.sim_time, acc[0], acc[2]))
        status = self.sim.step(acc, self.h)
        for name, ch in self.channels.items():
            i = DRIVE_INDEX[name]
            ch.servo.position = float(self.sim.dp[i])
            ch.servo.velocity = float(self.sim.dv[i])
        self.sim_time += self.h
        self.steps += 1
        if self.observers and self.steps % self._observe_every == 0:
            for fn in list(self.observers):
                try:
                    fn(self)
                except Exception as exc:  # an observer's bug must not stop the crane
                    self.observers.remove(fn)
                    self.pendant._log("runtime", "observer_error", detail=repr(exc))
        if status != "ok":
            self.fault = status
            for ch in self.channels.values():
                ch.emergency_stop()
            self.pendant._log("runtime", "fault", detail=status)

    def _guard_separation(self, acc: np.ndarray) -> None:
        """Brake trolleys and hoists before the four-bar runs out of reach.

        Two limits: the minimum trolley separation, and the reach |sep - L| / (L1 + L2)
        <= REACH_MAX (the loop cannot close at 1; cables lie flat long before). Both
        are checked on where the axes would stop if braked after this step.
        """
        c, h = self.config, self.h
        sv = self.servos
        names = ("trolley_1", "trolley_2", "hoist_1", "hoist_2")
        idx = (2, 3, 4, 5)

        def stop_pos(name: str, i: int) -> float:
            s = sv[name]
            v1 = s.velocity + acc[i] * h
            x1 = s.position + s.velocity * h + 0.5 * acc[i] * h * h
            return x1 + v1 * abs(v1) / (2 * s.max_accel) + v1 * h

        y1, y2, l1, l2 = (stop_pos(n, i) for n, i in zip(names, idx))
        now_reach = abs(sv["trolley_2"].position - sv["trolley_1"].position - c.payload_length) / (
            sv["hoist_1"].position + sv["hoist_2"].position
        )
        reach = abs(y2 - y1 - c.payload_length) / (l1 + l2)
        too_close = y2 - y1 < c.limits.min_trolley_separation and (
            sv["trolley_2"].velocity - sv["trolley_1"].velocity + (acc[3] - acc[2]) * h < 0
        )
        if too_close or (reach > REACH_MAX and reach > now_reach):
            for n, i in zip(names, idx):
                s = sv[n]
                acc[i] = max(-s.max_accel, min(s.max_accel, -s.velocity / h))

    def advance(self, seconds: float) -> None:
        """Step the physics by `seconds` of simulated time at once (tests, headless)."""
        with self._lock:
            for _ in range(int(round(seconds * self.rate_hz))):
                self._tick()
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
        last_pub = 0.0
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
                for _ in range(due):
                    self._tick()
                done += due
                if now - last_pub >= 1.0 / SNAPSHOT_HZ:
                    self.cpu_share = (time.thread_time() - cpu0) / max(now - cpu_t0, 1e-9)
                    self._publish()
                    last_pub = now
            time.sleep(0.002)

    # -- snapshots ---------------------------------------------------------------------
    def _publish(self) -> None:
        snap = self._make_snapshot()
        self._snapshot = snap
        self._snap_seq += 1
        self.history.append(
            (
                snap["time"],
                *[snap["angles_deg"][k] for k in ("phi_1", "phi_2", "theta_1", "theta_2")],
                *[snap["axes"][k]["velocity"] for k in CHANNELS],
            )
        )

    def snapshot(self) -> dict:
        # no lock: the snapshot is replaced whole, never mutated, so readers (REST, the
        # scene) never wait for the physics thread
        return dict(self._snapshot)

    @property
    def snapshot_seq(self) -> int:
        return self._snap_seq

    def _cable_geometry(self) -> tuple[np.ndarray, ...]:
        sim, H = self.sim, self.config.suspension_height
        h1, h2 = sim.hooks()
        top1 = np.array([sim.dp[0], sim.dp[2], H])
        top2 = np.array([sim.dp[1], sim.dp[3], H])
        return h1, h2, top1, top2

    def hook_angles(self) -> tuple[float, float, float, float]:
        """(phi_1, phi_2, theta_1, theta_2) in radians, now (physics thread or locked)."""
        h1, h2, top1, top2 = self._cable_geometry()
        th1, ph1 = cable_angles(h1, top1)
        th2, ph2 = cable_angles(h2, top2)
        return float(ph1), float(ph2), float(th1), float(th2)

    def _make_snapshot(self) -> dict:
        sim = self.sim
        h1, h2, top1, top2 = self._cable_geometry()
        th1, ph1 = cable_angles(h1, top1)
        th2, ph2 = cable_angles(h2, top2)
        R = quat_to_matrix(sim.y[3:7])
        beta, gamma, psi = payload_angles(R)
        b = sim.eq.body
        com = sim.y[0:3]
        ends = [com + R @ b.end_1, com + R @ b.end_2]
        axes = {}
        for name, ch in self.channels.items():
            axes[name] = {
                "position": ch.servo.position,
                "velocity": ch.servo.velocity,
                "shaping": ch.shaping,
            }
        deg = np.degrees
        return {
            "time": self.sim_time,
            "status": self.fault or sim.status,
            "paused": self.paused,
            "time_scale": self.time_scale,
            "axes": axes,
            "hooks": {"hook1": h1.tolist(), "hook2": h2.tolist()},
            "trolleys": {"trolley1": top1.tolist(), "trolley2": top2.tolist()},
            "payload": {"com": com.tolist(), "quat": sim.y[3:7].tolist()},
            "laser": [[float(e[0]), float(e[1])] for e in ends],
            "angles_deg": {
                "phi_1": float(deg(ph1)),
                "phi_2": float(deg(ph2)),
                "theta_1": float(deg(th1)),
                "theta_2": float(deg(th2)),
                "beta": float(deg(beta)),
                "gamma": float(deg(gamma)),
                "psi": float(deg(psi)),
            },
            "tensions_n": sim.tensions.tolist(),
            "constraint_drift_m": sim.drift,
            "pendant": self.pendant.state(),
            "estop": self.pendant.estop,
            "modes_hz": [m.frequency_hz for m in self.modes],
        }
