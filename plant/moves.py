"""Point-to-point moves: BCB profiles, optional shaping, residual amplitudes.

A BCB velocity profile at acceleration a is a ramp convolved with impulses
(+1, -1, -1, +1) at (0, t_a, t_a + t_c, 2 t_a + t_c), so its acceleration is a
sum of steps; shaping by impulses (t_j, A_j) convolves those steps. The plant takes
the shaper as plain arrays (it does not import the shapers package).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .config import CraneConfig
from .sim import DEFAULT_STEP, Trajectory, run_segments

BRIDGE, TROLLEY, HOIST = (0, 1), (2, 3), (4, 5)


def bcb_steps(distance: float, accel: float, v_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Acceleration steps (times s, jumps m/s^2) of a BCB move of `distance` m."""
    if not all(np.isfinite(v) for v in (distance, accel, v_max)):
        raise ValueError("distance, accel and v_max must be finite")
    if accel <= 0 or v_max <= 0:
        raise ValueError("accel and v_max must be positive")
    d = abs(distance)
    if d == 0:
        return np.zeros(0), np.zeros(0)
    ta = min(v_max / accel, np.sqrt(d / accel))  # triangular if v_max is never reached
    tc = d / (accel * ta) - ta
    s = np.sign(distance) * accel
    return np.array([0.0, ta, ta + tc, 2 * ta + tc]), s * np.array([1.0, -1.0, -1.0, 1.0])


# A shaper is an impulse sequence (times, amplitudes), or a schedule: a function of
# the time an acceleration pulse starts (s, from the start of the run) giving the
# sequence for that pulse. A schedule is how shaping follows a crane that hoists.
Sequence2 = tuple[np.ndarray, np.ndarray]
Shaper = Sequence2 | Callable[[float], Sequence2] | None


def shape_steps(
    times: np.ndarray, jumps: np.ndarray, shaper: Shaper, t0: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Convolve acceleration steps with an impulse sequence (times, amplitudes), or with
    each step's own sequence from a schedule (steps issued at t0 + times)."""
    if shaper is None or times.size == 0:
        return times, jumps
    if callable(shaper):
        # asked once per acceleration pulse (a BCB is two: a step and the step that
        # ends it). Shaping both steps of a pulse alike keeps its velocity change:
        # steps shaped by different sequences would leave the axis creeping.
        parts = [shape_steps(times[i : i + 2], jumps[i : i + 2], shaper(t0 + times[i]))
                 for i in range(0, times.size, 2)]  # fmt: skip
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    st, sa = (np.asarray(x, float) for x in shaper)
    if st.shape != sa.shape or st.ndim != 1 or st.size == 0:
        raise ValueError("shaper must be two equal-length 1-D arrays (times, amplitudes)")
    if not (np.all(np.isfinite(st)) and np.all(np.isfinite(sa))) or np.any(np.diff(st) < 0):
        raise ValueError("shaper times must be finite and sorted; amplitudes finite")
    return (times[:, None] + st[None, :]).ravel(), (jumps[:, None] * sa[None, :]).ravel()


@dataclass
class AxisCommand:
    """Acceleration steps applied to some drive axes, starting at t0."""

    axes: tuple[int, ...]
    times: np.ndarray
    jumps: np.ndarray
    t0: float = 0.0

    @property
    def end(self) -> float:
        return self.t0 + (float(self.times.max()) if self.times.size else 0.0)


def segments(commands: list[AxisCommand], t_final: float) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-constant drive accelerations (seg_t, seg_acc) over [0, t_final]."""
    ts, axs, js = [0.0, t_final], [], []
    for cmd in commands:
        for ax in cmd.axes:
            for t, j in zip(cmd.t0 + cmd.times, cmd.jumps):
                ts.append(t)
                axs.append(ax)
                js.append(j)
    knots = np.unique(np.round(np.array(ts), 12))
    knots = np.append(knots[knots < t_final - 1e-9], t_final)
    acc = np.zeros((knots.size - 1, 6))
    for t, ax, j in zip(ts[2:], axs, js):
        k = int(np.searchsorted(knots, round(t, 12)))
        acc[k:, ax] += j
    acc[np.abs(acc) < 1e-12] = 0.0  # exact cancellation after the last step
    return knots, acc


@dataclass
class MoveResult:
    trajectory: Trajectory
    command_end_s: float
    residual_pp_m: dict = field(default_factory=dict)
    max_tension_n: list = field(default_factory=list)

    @property
    def status(self) -> str:
        return self.trajectory.status

    def to_dict(self) -> dict:
        return {
            "residual_pp_m": self.residual_pp_m,
            "max_tension_n": self.max_tension_n,
            "min_tension_n": [float(x) for x in self.trajectory.tensions.min(axis=0)],
            "constraint_drift_m": self.trajectory.constraint_drift_m,
            "command_end_s": self.command_end_s,
            "status": self.status,
        }


def residuals(traj: Trajectory, t_from: float) -> dict:
    """Peak-to-peak hook displacement in x and y after t_from, per hook, and the total."""
    sel = traj.t >= t_from - 1e-9
    out = {}
    for name, hook in (("hook1", traj.hook_1), ("hook2", traj.hook_2)):
        h = hook[sel]
        if h.shape[0] == 0:
            out[name] = {"x": float("nan"), "y": float("nan"), "total": float("nan")}
            continue
        x = float(np.ptp(h[:, 0]))
        y = float(np.ptp(h[:, 1]))
        out[name] = {"x": x, "y": y, "total": float(np.hypot(x, y))}
    return out


def simulate_move(
    c: CraneConfig,
    trolley: float = 0.0,
    bridge: float = 0.0,
    pause: float = 0.5,
    trolley_shaper: Shaper = None,
    bridge_shaper: Shaper = None,
    duration: float = 60.0,
    h_max: float = DEFAULT_STEP,
    record_every: int = 1,
    hoist_to: tuple[float | None, float | None] = (None, None),
) -> MoveResult:
    """Trolley move (both trolleys), a pause, then the bridge move; `duration` s after.

    Distances in m (signed), pause and duration in s. `hoist_to` (cable 1, cable 2; None
    keeps a cable) hoists from the configured lengths at the hoist limits, starting with
    the first command. Residual amplitudes are measured from the end of the last
    (shaped or hoisting) command.
    """
    for name, v in (
        ("trolley", trolley),
        ("bridge", bridge),
        ("pause", pause),
        ("duration", duration),
    ):
        if not np.isfinite(v):
            raise ValueError(f"{name} must be a finite number")
    if pause < 0 or duration <= 0:
        raise ValueError("pause must be >= 0 and duration > 0")
    lim = c.limits
    for name, d, room in (
        ("trolley", trolley, lim.workspace_y),
        ("bridge", bridge, lim.workspace_x),
    ):
        if abs(d) > room:
            raise ValueError(f"{name}: a {d:g} m move does not fit the {room:g} m travel")
    cmds = hoist_commands(c, hoist_to)
    t_next = 0.0
    if trolley:
        steps = bcb_steps(trolley, lim.max_accel, lim.max_velocity)
        tt, tj = shape_steps(*steps, trolley_shaper, 0.0)
        cmds.append(AxisCommand(TROLLEY, tt, tj, 0.0))
        t_next = cmds[-1].end + pause
    if bridge:
        bt, bj = shape_steps(*bcb_steps(bridge, lim.max_accel, lim.max_velocity), bridge_shaper,
                             t_next)  # fmt: skip
        cmds.append(AxisCommand(BRIDGE, bt, bj, t_next))
    t_end = max([cmd.end for cmd in cmds], default=0.0)
    seg_t, seg_acc = segments(cmds, t_end + duration)
    traj = run_segments(c, seg_t, seg_acc, h_max, record_every)
    res = MoveResult(traj, t_end)
    res.residual_pp_m = residuals(traj, t_end)
    res.max_tension_n = [float(x) for x in traj.tensions.max(axis=0)]
    return res


def hoist_commands(c: CraneConfig, hoist_to: tuple[float | None, float | None]) -> list:
    """BCB hoist moves from the configured cable lengths to the targets, from t = 0."""
    lim = c.limits
    out = []
    for i, (target, start) in enumerate(zip(hoist_to, (c.cable_length_1, c.cable_length_2))):
        if target is None:
            continue
        if not (np.isfinite(target) and lim.cable_min <= target <= lim.cable_max):
            raise ValueError(
                f"hoist_to: cable {i + 1} to {target!r} m is outside the hoist range "
                f"{lim.cable_min:g}-{lim.cable_max:g} m"
            )
        ht, hj = bcb_steps(target - start, lim.hoist_accel, lim.hoist_speed)
        out.append(AxisCommand((HOIST[i],), ht, hj, 0.0))
    return out


def cable_length_at(c: CraneConfig, hoist_to: tuple[float | None, float | None], t: float):
    """The cable lengths hoist_commands give at time t (the plan a schedule follows)."""
    lengths = [c.cable_length_1, c.cable_length_2]
    for cmd in hoist_commands(c, hoist_to):
        i = HOIST.index(cmd.axes[0])
        for ts, j in zip(cmd.t0 + cmd.times, cmd.jumps):
            if t > ts:
                lengths[i] += 0.5 * j * (t - ts) ** 2  # each acceleration step, integrated
    return tuple(lengths)
