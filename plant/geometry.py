"""Angles the user sees, from hook positions and body orientation (vectorized)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def cable_angles(hook: np.ndarray, top: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi): cable swing in the trolley (y-z) and bridge (x-z) planes, rad."""
    d = np.asarray(hook) - np.asarray(top)
    theta = np.arctan2(d[..., 1], -d[..., 2])
    phi = np.arctan2(d[..., 0], -d[..., 2])
    return theta, phi


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) w,x,y,z -> rotation matrices (..., 3, 3)."""
    q = np.asarray(q, float)
    if q.ndim == 1:  # one pose (the live loop, 50 times a second): no stacking
        w, x, y, z = (float(v) for v in q)
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack(
                [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)], -1
            ),
            np.stack(
                [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)], -1
            ),
            np.stack(
                [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)], -1
            ),
        ],
        -2,
    )


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """One rotation matrix -> unit quaternion w,x,y,z (w >= 0).

    Shepperd's method (J. Guidance Control 1(3), 1978): the largest of 4w^2, 4x^2, 4y^2,
    4z^2 read off the trace and diagonal is the pivot, so no division is near zero. Our
    own, not scipy's Rotation: that import costs a command about 0.3 s.
    """
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    k = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)  # 4 w
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])  # 4 x
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - R[0, 0] + R[1, 1] - R[2, 2])  # 4 y
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 - R[0, 0] - R[1, 1] + R[2, 2])  # 4 z
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    q /= np.linalg.norm(q)  # a matrix off orthonormal by rounding still gives a unit q
    return q if q[0] >= 0 else -q


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x: skew(v) @ u is the cross product v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotvec_to_matrix(v: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (axis times angle), by Rodrigues' formula
    R = I + (sin t / t) K + ((1 - cos t) / t^2) K^2, K = [v]x, t = |v|. Near t = 0 the
    two factors are their Taylor series to t^2 (error t^4 / 120: nothing at the 1e-6
    steps the modal Jacobian takes). Our own for the reason matrix_to_quat is."""
    v = np.asarray(v, dtype=float)
    t2 = float(v @ v)
    if t2 < 1e-8:
        a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
    else:
        t = np.sqrt(t2)
        a, b = np.sin(t) / t, (1.0 - np.cos(t)) / t2
    K = skew(v)
    return np.eye(3) + a * K + b * (K @ K)


def payload_angles(R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(beta pitch about x, gamma twist about z, psi roll about the hook line), rad.

    R = Rz(gamma) Rx(beta) Ry(psi) with body y the hook line.
    """
    R = np.asarray(R)
    e = R[..., :, 1]
    beta = np.arcsin(np.clip(e[..., 2], -1, 1))
    gamma = np.arctan2(-e[..., 0], e[..., 1])
    cg, sg = np.cos(gamma), np.sin(gamma)
    cb, sb = np.cos(beta), np.sin(beta)
    # first row of Rx(beta)^T Rz(gamma)^T R: Ry(psi) = [[c, 0, s], ...]
    r0 = cg[..., None] * R[..., 0, :] + sg[..., None] * R[..., 1, :]
    del cb, sb
    psi = np.arctan2(r0[..., 2], r0[..., 0])
    return beta, gamma, psi


@dataclass(frozen=True)
class Pose:
    """Where everything is, at one instant or over a trajectory (leading axes broadcast).

    hooks and tops (cable ends at the hooks and at the trolleys), com and R (the rigid
    body), marks (the floor points below both payload ends, where the laser pointers
    land: x, y), and the angles the user sees (rad).
    """

    hooks: tuple[np.ndarray, np.ndarray]
    tops: tuple[np.ndarray, np.ndarray]
    com: np.ndarray
    R: np.ndarray
    ends: tuple[np.ndarray, np.ndarray]
    angles: dict[str, np.ndarray]

    @property
    def marks(self) -> tuple[np.ndarray, np.ndarray]:
        return self.ends[0][..., :2], self.ends[1][..., :2]


def crane_pose(
    com: np.ndarray,
    quat: np.ndarray,
    drive_pos: np.ndarray,
    body: object,
    suspension_height: float,
) -> Pose:
    """The one geometry of the crane: from the body state (com, quaternion), the drive
    positions (AXES order: bridge 1, bridge 2, trolley 1, trolley 2, hoist 1, hoist 2)
    and the rigid body's body-frame points (plant.body.RigidBody)."""
    com = np.asarray(com, float)
    R = quat_to_matrix(quat)
    dp = np.asarray(drive_pos, float)

    def world(p: np.ndarray) -> np.ndarray:
        return com + np.einsum("...ij,j->...i", R, p)

    h1, h2 = world(body.hook_1), world(body.hook_2)
    z = np.full(dp.shape[:-1], float(suspension_height))
    t1 = np.stack([dp[..., 0], dp[..., 2], z], -1)
    t2 = np.stack([dp[..., 1], dp[..., 3], z], -1)
    angles = seen_angles((h1, h2), (t1, t2), R)
    return Pose((h1, h2), (t1, t2), com, R, (world(body.end_1), world(body.end_2)), angles)


def seen_angles(hooks: tuple, tops: tuple, R: np.ndarray) -> dict[str, np.ndarray]:
    """theta_1, theta_2, phi_1, phi_2 (cables) and beta, gamma, psi (payload), rad."""
    th1, ph1 = cable_angles(hooks[0], tops[0])
    th2, ph2 = cable_angles(hooks[1], tops[1])
    beta, gamma, psi = payload_angles(R)
    return {"theta_1": th1, "theta_2": th2, "phi_1": ph1, "phi_2": ph2,
            "beta": beta, "gamma": gamma, "psi": psi}  # fmt: skip
