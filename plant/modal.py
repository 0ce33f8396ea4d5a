"""Linearization about the equilibrium: frequencies, damping ratios, mode shapes.

Coordinates x = (dr, dth): COM displacement and a small world-frame rotation,
R = exp([dth]x) R0. Potential V = m g z_com is linear in x, so all stiffness
comes from constraint curvature: K = N^T (sum_i lam_i Hess g_i) N on the null
space N of the constraint Jacobian, with the static multipliers lam_i. Mass
M = N^T diag(m I, I_world) N; damping from the linearized damping forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import CraneConfig
from .eigen import eigh_general, null_space, signed_columns
from .equilibrium import Equilibrium, equilibrium
from .geometry import crane_pose, matrix_to_quat, rotvec_to_matrix, skew

ANGLE_ORDER = ("phi_1", "phi_2", "theta_1", "theta_2", "beta", "gamma", "psi")

ANGLE_NAMES = ("phi_1", "phi_2", "theta_1", "theta_2", "beta", "gamma", "psi")


@dataclass(frozen=True)
class Mode:
    frequency_hz: float  # undamped natural frequency
    damping_ratio: float
    shape: dict[str, float]  # ANGLE_NAMES -> amplitude, scaled (see modes())

    @property
    def phi(self) -> tuple[float, float]:
        return self.shape["phi_1"], self.shape["phi_2"]

    @property
    def theta(self) -> tuple[float, float]:
        return self.shape["theta_1"], self.shape["theta_2"]

    def to_dict(self) -> dict:
        return {
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "phi": list(self.phi),
            "theta": list(self.theta),
            "payload": {k: self.shape[k] for k in ("beta", "gamma", "psi")},
        }


@dataclass(frozen=True)
class Linearization:
    mass: np.ndarray  # reduced 4x4
    stiffness: np.ndarray
    damping: np.ndarray
    basis: np.ndarray  # 6x4 null-space basis N
    angle_jacobian: np.ndarray  # 7x6: d(angles)/dx at equilibrium
    eq: Equilibrium


def _angles_at(x: np.ndarray, eq: Equilibrium, c: CraneConfig) -> np.ndarray:
    R = rotvec_to_matrix(x[3:]) @ eq.rotation
    y1, y2 = eq.trolley_y
    dp = np.array([eq.bridge_x, eq.bridge_x, y1, y2, c.cable_length_1, c.cable_length_2])
    a = crane_pose(eq.com + x[:3], matrix_to_quat(R), dp, eq.body, c.suspension_height).angles
    return np.array([a[k] for k in ANGLE_ORDER], float)


def linearize(c: CraneConfig, eq: Equilibrium | None = None) -> Linearization:
    eq = eq or equilibrium(c)
    b = eq.body
    H = c.suspension_height
    R0 = eq.rotation
    tops = [np.array([eq.bridge_x, y, H]) for y in eq.trolley_y]
    rhos = [R0 @ b.hook_1, R0 @ b.hook_2]
    ds = [eq.com + r - s for r, s in zip(rhos, tops)]
    J = np.array([np.concatenate([d, np.cross(r, d)]) for d, r in zip(ds, rhos)])
    lam = eq.tensions / np.array([c.cable_length_1, c.cable_length_2])
    Hs = np.zeros((6, 6))
    for li, d, r in zip(lam, ds, rhos):
        S = skew(r)
        Hg = np.zeros((6, 6))
        Hg[:3, :3] = np.eye(3)
        Hg[:3, 3:] = -S
        Hg[3:, :3] = -S.T
        Hg[3:, 3:] = S.T @ S + 0.5 * (np.outer(d, r) + np.outer(r, d)) - np.dot(d, r) * np.eye(3)
        Hs += li * Hg
    M6 = np.zeros((6, 6))
    M6[:3, :3] = b.mass * np.eye(3)
    M6[3:, 3:] = R0 @ b.inertia @ R0.T
    C6 = np.zeros((6, 6))
    if c.damping:
        for B, d, r, L in zip(
            (c.cable_damping_1, c.cable_damping_2), ds, rhos, (c.cable_length_1, c.cable_length_2)
        ):
            n = d / np.linalg.norm(d)
            G = np.hstack([np.eye(3), -skew(r)])  # hook velocity = G x'
            C6 += G.T @ ((B / L**2) * (np.eye(3) - np.outer(n, n))) @ G
        G = np.hstack([np.eye(3), -skew(R0 @ b.plate_com)])
        C6 += c.payload_drag * G.T @ G
    N = null_space(J)
    h = 1e-6
    Ja = np.column_stack(
        [(_angles_at(h * e, eq, c) - _angles_at(-h * e, eq, c)) / (2 * h) for e in np.eye(6)]
    )
    return Linearization(N.T @ M6 @ N, N.T @ Hs @ N, N.T @ C6 @ N, N, Ja, eq)


def _scaled_shape(vec: np.ndarray) -> dict[str, float]:
    """Scale so the largest |hook angle| is +1 (phase-aligned real part if complex)."""
    hooks = vec[:4]
    k = int(np.argmax(np.abs(hooks)))
    v = vec / hooks[k]
    return {n: float(np.real(x)) for n, x in zip(ANGLE_NAMES, v)}


def modes(c: CraneConfig, eq: Equilibrium | None = None) -> list[Mode]:
    """The four modes sorted by frequency; shapes as hook and payload angles."""
    lin = linearize(c, eq)
    if np.any(np.linalg.eigvalsh(0.5 * (lin.stiffness + lin.stiffness.T)) <= 0):
        raise ValueError("configuration: the equilibrium is not stable")
    T = lin.angle_jacobian @ lin.basis
    out = []
    if not c.damping:
        w2, V = eigh_general(lin.stiffness, lin.mass)
        for k in range(w2.size):
            out.append(Mode(float(np.sqrt(w2[k]) / (2 * np.pi)), 0.0, _scaled_shape(T @ V[:, k])))
        return out
    n = lin.mass.shape[0]
    Mi = np.linalg.inv(lin.mass)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ lin.stiffness, -Mi @ lin.damping]])
    lamb, V = np.linalg.eig(A)
    keep = np.imag(lamb) > 0
    for lm, v in sorted(zip(lamb[keep], V[:n, keep].T), key=lambda p: abs(p[0])):
        wn = abs(lm)
        out.append(Mode(float(wn / (2 * np.pi)), float(-np.real(lm) / wn), _scaled_shape(T @ v)))
    if len(out) != n:
        raise ValueError("configuration: a mode is overdamped")
    return out


def modal_basis(c: CraneConfig, eq: Equilibrium | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies Hz, 6x4 mode vectors in x = (dr, dth)), undamped, sorted; each
    vector signed so its largest component is positive."""
    lin = linearize(c, eq)
    w2, V = eigh_general(lin.stiffness, lin.mass)
    return np.sqrt(w2) / (2 * np.pi), signed_columns(lin.basis @ V)


def displaced_state(
    c: CraneConfig, weights: np.ndarray, eq: Equilibrium | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rest state displaced by sum_k weights[k] * mode_k (unit-mass-normalized), at rest.

    Projected back onto the cable constraints so the nonlinear model starts exact.
    """
    from . import kernel as K  # noqa: N812
    from .geometry import matrix_to_quat
    from .sim import pack_params, rest_state

    eq = eq or equilibrium(c)
    _, vecs = modal_basis(c, eq)
    x = vecs @ np.asarray(weights, float)
    y, dp, dv = rest_state(c, eq)
    y[0:3] = eq.com + x[:3]
    y[3:7] = matrix_to_quat(rotvec_to_matrix(x[3:]) @ eq.rotation)
    for _ in range(3):
        K.project(y, dp, dv, pack_params(c, eq))
    return y, dp, dv


def modal_coordinates(
    c: CraneConfig, com: np.ndarray, quat: np.ndarray, eq: Equilibrium | None = None
) -> np.ndarray:
    """Least-squares modal coordinates (n, 4) of recorded poses about the rest state."""
    from scipy.spatial.transform import Rotation

    eq = eq or equilibrium(c)
    _, vecs = modal_basis(c, eq)
    R = Rotation.from_quat(np.column_stack([quat[:, 1:], quat[:, :1]])).as_matrix()
    dth = Rotation.from_matrix(R @ eq.rotation.T).as_rotvec()
    x = np.column_stack([com - eq.com, dth])
    eta, *_ = np.linalg.lstsq(vecs, x.T, rcond=None)
    return eta.T


def axis_modes(c: CraneConfig, axis: str) -> list[Mode]:
    """The modes a drive axis excites: the trolley pendulum, or the bridge-direction modes.

    The trolley mode is the one with the largest theta; the bridge modes are the others
    with a visible phi (the rectangle's twist mode has phi_1 = -phi_2, so it counts).
    """
    return select_axis_modes(modes(c), axis)


def select_axis_modes(ms: list[Mode], axis: str) -> list[Mode]:
    """axis_modes' rule applied to modes already found (a ModeMap's, while hoisting)."""
    trolley = max(ms, key=lambda m: abs(m.theta[0]) + abs(m.theta[1]))
    if axis == "trolley":
        return [trolley]
    if axis == "bridge":
        return [m for m in ms if m is not trolley and abs(m.phi[0]) + abs(m.phi[1]) > 0.05]
    raise ValueError(f"axis must be trolley or bridge, got {axis!r}")


def step_amplitudes(c: CraneConfig, axis: str, accel: float | None = None) -> np.ndarray:
    """Hook-angle amplitude (rad) each linear mode swings at after one step of drive
    acceleration (the thesis' "amplitude per unit impulse"), shape (4 modes, 2 hooks).

    In the drive frame a step a of the bridge (x) or of both trolleys (y) is a steady
    pseudo-force -m a on the body; with mass-normalized modes v_k the modal equation is
    eta_k'' + w_k^2 eta_k = -v_k . F, so eta_k swings by |v_k . F| / w_k^2 about its new
    offset. Hook angle = the angle Jacobian times the mode. Undamped modes.
    """
    if axis not in ("bridge", "trolley"):
        raise ValueError(f"axis must be trolley or bridge, got {axis!r}")
    a = c.limits.max_accel if accel is None else float(accel)
    lin = linearize(c)
    w2, V = eigh_general(lin.stiffness, lin.mass)
    vecs = lin.basis @ V
    F = np.zeros(6)
    F[0 if axis == "bridge" else 1] = -lin.eq.body.mass * a
    rows = (0, 1) if axis == "bridge" else (2, 3)  # phi_1, phi_2 or theta_1, theta_2
    T = lin.angle_jacobian[list(rows)]
    eta = np.abs(vecs.T @ F) / w2
    return np.abs(T @ vecs).T * eta[:, None]
