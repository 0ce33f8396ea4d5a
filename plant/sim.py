"""Running the compiled core: parameters, initial state, trajectories, stepping."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel as K  # noqa: N812
from .body import rigid_body
from .config import CraneConfig
from .equilibrium import Equilibrium, equilibrium
from .geometry import (
    Pose,
    crane_pose,
    matrix_to_quat,
    quat_to_matrix,
    seen_angles,
)

AXES = ("bridge_1", "bridge_2", "trolley_1", "trolley_2", "hoist_1", "hoist_2")
ANGLE_NAMES = ("theta_1", "theta_2", "phi_1", "phi_2", "beta", "gamma", "psi")  # pose_now's
STATUS_NAMES = {K.STATUS_OK: "ok", K.STATUS_SLACK: "slack_cable", K.STATUS_FAULT: "numerical_fault"}
DEFAULT_STEP = 0.01  # s; RK4 phase error ~ (w h)^5/120 per step: a 60 s move stays < 1e-6 m


def pack_params(c: CraneConfig, eq: Equilibrium | None = None) -> np.ndarray:
    eq = eq or equilibrium(c)
    b = eq.body
    P = np.zeros(K.PARAM_SIZE)
    P[K.P_MASS] = b.mass
    P[K.P_G] = c.gravity
    P[K.P_IB : K.P_IB + 9] = b.inertia.ravel()
    P[K.P_IBI : K.P_IBI + 9] = np.linalg.inv(b.inertia).ravel()
    P[K.P_B1 : K.P_B1 + 3] = b.hook_1
    P[K.P_B2 : K.P_B2 + 3] = b.hook_2
    P[K.P_BP : K.P_BP + 3] = b.plate_com
    P[K.P_C1], P[K.P_C2], P[K.P_CP] = c.cable_damping_1, c.cable_damping_2, c.payload_drag
    P[K.P_DAMP] = 1.0 if c.damping else 0.0
    P[K.P_H] = c.suspension_height
    return P


def rest_state(c: CraneConfig, eq: Equilibrium | None = None) -> tuple[np.ndarray, ...]:
    """(y, drive positions, drive velocities) hanging at rest."""
    eq = eq or equilibrium(c)
    y = np.zeros(13)
    y[0:3] = eq.com
    y[3:7] = matrix_to_quat(eq.rotation)
    dp = np.array(
        [eq.bridge_x, eq.bridge_x, *eq.trolley_y, c.cable_length_1, c.cable_length_2], float
    )
    return y, dp, np.zeros(6)


@dataclass
class Trajectory:
    """Recorded time series (SI units, angles rad)."""

    t: np.ndarray
    com: np.ndarray  # (n, 3)
    quat: np.ndarray  # (n, 4)
    velocity: np.ndarray
    omega_body: np.ndarray
    drive_pos: np.ndarray  # (n, 6) in AXES order
    drive_vel: np.ndarray
    tensions: np.ndarray  # (n, 2), N (at the start of each recorded step)
    hook_1: np.ndarray  # (n, 3)
    hook_2: np.ndarray
    status: str
    constraint_drift_m: float  # largest cable-length error before projection
    steps: int

    def pose(self, c: CraneConfig) -> Pose:
        """Hooks, cable tops, laser marks and angles over time (see geometry.crane_pose)."""
        return crane_pose(self.com, self.quat, self.drive_pos, rigid_body(c), c.suspension_height)

    def angles(self, suspension_height: float) -> dict[str, np.ndarray]:
        """theta_1, theta_2, phi_1, phi_2, beta, gamma, psi over time, rad."""
        z = np.full(self.t.size, suspension_height)
        tops = tuple(
            np.column_stack([self.drive_pos[:, i], self.drive_pos[:, 2 + i], z]) for i in (0, 1)
        )
        return seen_angles((self.hook_1, self.hook_2), tops, quat_to_matrix(self.quat))


def run_segments(
    c: CraneConfig,
    seg_t: np.ndarray,
    seg_acc: np.ndarray,
    h_max: float = DEFAULT_STEP,
    record_every: int = 1,
    state: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    params: np.ndarray | None = None,
) -> Trajectory:
    """Integrate from rest (or `state`) through piecewise-constant drive accelerations."""
    seg_t = np.ascontiguousarray(seg_t, float)
    seg_acc = np.ascontiguousarray(seg_acc, float)
    if seg_acc.ndim != 2 or seg_acc.shape[1] != 6 or seg_t.size != seg_acc.shape[0] + 1:
        raise ValueError("need seg_t of n+1 times and seg_acc of shape (n, 6)")
    if not (np.all(np.isfinite(seg_t)) and np.all(np.isfinite(seg_acc))):
        raise ValueError("drive inputs must be finite (no NaN or inf)")
    if np.any(np.diff(seg_t) < 0):
        raise ValueError("segment times must not decrease")
    if not h_max > 0:
        raise ValueError("step must be positive")
    y, dp, dv = (np.array(a, float) for a in (state or rest_state(c)))
    P = pack_params(c) if params is None else params
    n_steps = int(np.sum(np.ceil(np.diff(seg_t) / h_max - 1e-9)))
    out = np.zeros((n_steps // record_every + 3, K.ROW))
    rows, status, drift, steps = K.simulate_segments(
        y, dp, dv, seg_t, seg_acc, h_max, P, out, record_every
    )
    o = out[:rows]
    return Trajectory(
        t=o[:, K.C_T],
        com=o[:, K.C_R : K.C_R + 3],
        quat=o[:, K.C_Q : K.C_Q + 4],
        velocity=o[:, K.C_V : K.C_V + 3],
        omega_body=o[:, K.C_W : K.C_W + 3],
        drive_pos=o[:, K.C_DP : K.C_DP + 6],
        drive_vel=o[:, K.C_DV : K.C_DV + 6],
        tensions=o[:, K.C_TEN : K.C_TEN + 2],
        hook_1=o[:, K.C_H1 : K.C_H1 + 3],
        hook_2=o[:, K.C_H2 : K.C_H2 + 3],
        status=STATUS_NAMES[int(status)],
        constraint_drift_m=float(drift),
        steps=int(steps),
    )


def energy(c: CraneConfig, traj: Trajectory) -> np.ndarray:
    """Kinetic + gravitational energy of payload and hooks, J (zero at the floor)."""
    from .body import rigid_body

    b = rigid_body(c)
    ke = 0.5 * b.mass * np.sum(traj.velocity**2, axis=1)
    ke += 0.5 * np.einsum("ni,ij,nj->n", traj.omega_body, b.inertia, traj.omega_body)
    return ke + b.mass * c.gravity * traj.com[:, 2]


class Simulator:
    """A crane stepped a little at a time (the live runtime's plant).

    step() takes drive accelerations held over the step; the status latches on the
    first slack cable or numerical fault and further steps are refused.
    """

    def __init__(self, c: CraneConfig) -> None:
        self.config = c
        self.eq = equilibrium(c)
        self.params = pack_params(c, self.eq)
        self.y, self.dp, self.dv = rest_state(c, self.eq)
        self.t = 0.0
        self.status = "ok"
        self.drift = 0.0
        self._work = np.zeros((8, 13))
        b = self.eq.body
        self._pose_pts = np.array([b.hook_1, b.hook_2, b.end_1, b.end_2], float)
        self._pose_out = np.zeros(28)
        # multipliers at rest, so tensions read right before the first step
        self.lam = self.eq.tensions / np.array([c.cable_length_1, c.cable_length_2])
        # compile (or load from cache) now, not inside the first live step: a cold numba
        # cache takes seconds, and the live runtime holds its lock while stepping
        K.rk4_step(
            self.y.copy(),
            self.dp.copy(),
            self.dv.copy(),
            np.zeros(6),
            1e-3,
            self.params,
            np.zeros((8, 13)),
            np.zeros(2),
        )
        K.rk4_steps(self.y.copy(), self.dp.copy(), self.dv.copy(), np.zeros((1, 6)), 1e-3,
                    self.params, np.zeros((8, 13)), np.zeros(2))  # fmt: skip

    def step(self, accel: np.ndarray, h: float) -> str:
        if self.status != "ok":
            return self.status
        a = (
            accel
            if isinstance(accel, np.ndarray) and accel.dtype == float
            else np.asarray(accel, float)
        )
        if a.shape != (6,) or not math.isfinite(float(a.sum())):  # NaN or inf anywhere
            raise ValueError("accel must be 6 finite numbers (AXES order)")
        st, dr = K.rk4_step(self.y, self.dp, self.dv, a, h, self.params, self._work, self.lam)
        self.t += h
        self.drift = max(self.drift, dr)
        self.status = STATUS_NAMES[int(st)]
        return self.status

    def run_steps(self, accels: np.ndarray, h: float) -> int:
        """step() for each row of accels (n x 6, AXES order) in one compiled call; stops
        at a fault (status says which). Returns the steps taken."""
        if self.status != "ok":
            return 0
        a = np.ascontiguousarray(accels, dtype=float)
        if a.ndim != 2 or a.shape[1] != 6 or not np.isfinite(a).all():
            raise ValueError("accels must be n x 6 finite numbers (AXES order)")
        n, st, dr = K.rk4_steps(self.y, self.dp, self.dv, a, h, self.params, self._work, self.lam)
        for _ in range(n):  # the same clock as n step() calls, to the last bit
            self.t += h
        self.drift = max(self.drift, dr)
        self.status = STATUS_NAMES[int(st)]
        return int(n)

    @property
    def tensions(self) -> np.ndarray:
        return self.lam * self.dp[4:6]

    def pose(self) -> Pose:
        """Hooks, cable tops, laser marks and angles now: geometry.crane_pose's numbers,
        computed by its compiled one-instant form (kernel.pose_now, a tenth of the cost;
        the live crane asks 30 times a second)."""
        o = self._pose_out
        K.pose_now(self.y, self.dp, self._pose_pts, self.config.suspension_height, o)
        z = self.config.suspension_height
        tops = (np.array([self.dp[0], self.dp[2], z]), np.array([self.dp[1], self.dp[3], z]))
        angles = dict(zip(ANGLE_NAMES, o[21:28]))
        return Pose((o[9:12].copy(), o[12:15].copy()), tops, self.y[0:3].copy(),
                    o[0:9].reshape(3, 3).copy(), (o[15:18].copy(), o[18:21].copy()),
                    angles)  # fmt: skip

    def hooks(self) -> tuple[np.ndarray, np.ndarray]:
        hp = K.hook_positions(self.y, self.params)
        return np.array(hp[:3]), np.array(hp[3:])
