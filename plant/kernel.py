"""Compiled core: rigid body on two cable constraints, RK4, projection.

State y (13): r (COM, world), q (unit quaternion w,x,y,z: body -> world),
v (COM velocity), W (angular velocity, body frame). Drives (6 axes: bridge x at
trolley 1, bridge x at trolley 2, trolley y1, y2, cable L1, L2) are kinematic:
position, velocity and a constant acceleration over each step, so each RK4 stage
sees the exact drive state. Constraints g_i = (|p_i - s_i|^2 - L_i^2)/2 = 0 with
p_i the hook and s_i its suspension point; their multipliers give the tensions.

Params (float64[PARAM_SIZE]): see pack_params in sim.py for the layout.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .blas_probe import preload_cython_blas

preload_cython_blas()  # before the first dispatch loads numba's registries (see there)

P_MASS, P_G, P_IB, P_IBI, P_B1, P_B2, P_BP = 0, 1, 2, 11, 20, 23, 26
P_C1, P_C2, P_CP, P_DAMP, P_H = 29, 30, 31, 32, 33
PARAM_SIZE = 34

STATUS_OK, STATUS_SLACK, STATUS_FAULT = 0, 1, 2
# Output row layout (one row per recorded step)
ROW = 34
C_T, C_R, C_Q, C_V, C_W, C_DP, C_DV, C_TEN, C_H1, C_H2 = 0, 1, 4, 8, 11, 14, 20, 26, 28, 31

_opts = {"cache": True, "nogil": True, "fastmath": False, "error_model": "numpy"}


@njit(**_opts)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(**_opts)
def rot(q0: float, q1: float, q2: float, q3: float) -> tuple:
    """Rotation matrix of a unit quaternion, as 9 scalars row-major."""
    return (
        1 - 2 * (q2 * q2 + q3 * q3),
        2 * (q1 * q2 - q0 * q3),
        2 * (q1 * q3 + q0 * q2),
        2 * (q1 * q2 + q0 * q3),
        1 - 2 * (q1 * q1 + q3 * q3),
        2 * (q2 * q3 - q0 * q1),
        2 * (q1 * q3 - q0 * q2),
        2 * (q2 * q3 + q0 * q1),
        1 - 2 * (q1 * q1 + q2 * q2),
    )


@njit(**_opts)
def _mv(R, x, y, z):
    return (
        R[0] * x + R[1] * y + R[2] * z,
        R[3] * x + R[4] * y + R[5] * z,
        R[6] * x + R[7] * y + R[8] * z,
    )


@njit(**_opts)
def _mtv(R, x, y, z):
    return (
        R[0] * x + R[3] * y + R[6] * z,
        R[1] * x + R[4] * y + R[7] * z,
        R[2] * x + R[5] * y + R[8] * z,
    )


@njit(**_opts)
def _m3(M, off, x, y, z):
    return (
        M[off] * x + M[off + 1] * y + M[off + 2] * z,
        M[off + 3] * x + M[off + 4] * y + M[off + 5] * z,
        M[off + 6] * x + M[off + 7] * y + M[off + 8] * z,
    )


@njit(**_opts)
def _cable(y, R, ww, dp, dv, da, P, i):
    """Per-cable terms: d (hook - top), c = b x R^T d, gamma, rho, d'."""
    off = P_B1 if i == 0 else P_B2
    b0, b1, b2 = P[off], P[off + 1], P[off + 2]
    rho = _mv(R, b0, b1, b2)
    d0 = y[0] + rho[0] - dp[i]
    d1 = y[1] + rho[1] - dp[2 + i]
    d2 = y[2] + rho[2] - P[P_H]
    wr = _cross(ww[0], ww[1], ww[2], rho[0], rho[1], rho[2])
    dd0 = y[7] + wr[0] - dv[i]
    dd1 = y[8] + wr[1] - dv[2 + i]
    dd2 = y[9] + wr[2]
    wwr = _cross(ww[0], ww[1], ww[2], wr[0], wr[1], wr[2])
    Lc, Lv, La = dp[4 + i], dv[4 + i], da[4 + i]
    gam = (
        Lv * Lv
        + Lc * La
        - (dd0 * dd0 + dd1 * dd1 + dd2 * dd2)
        - (d0 * wwr[0] + d1 * wwr[1] + d2 * wwr[2])
        + (d0 * da[i] + d1 * da[2 + i])
    )
    db = _mtv(R, d0, d1, d2)
    c = _cross(b0, b1, b2, db[0], db[1], db[2])
    return (d0, d1, d2), c, gam, rho, (dd0, dd1, dd2)


@njit(**_opts)
def _schur(m, P, d1, c1, d2, c2):
    """J M^-1 J^T (2x2, symmetric) and M^-1 applied to c1, c2."""
    ic0 = _m3(P, P_IBI, c1[0], c1[1], c1[2])
    ic1 = _m3(P, P_IBI, c2[0], c2[1], c2[2])
    A00 = (d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2) / m + (
        c1[0] * ic0[0] + c1[1] * ic0[1] + c1[2] * ic0[2]
    )
    A11 = (d2[0] ** 2 + d2[1] ** 2 + d2[2] ** 2) / m + (
        c2[0] * ic1[0] + c2[1] * ic1[1] + c2[2] * ic1[2]
    )
    A01 = (d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]) / m + (
        c1[0] * ic1[0] + c1[1] * ic1[1] + c1[2] * ic1[2]
    )
    return A00, A01, A11, ic0, ic1


@njit(**_opts)
def _damping(d, dd, rho, B, f, t):
    """Cable-trolley viscous damping as a hook force: -B/L^2 times d' across the cable.

    (Torque B * cable rate at the trolley, carried by a massless cable.)
    """
    nn = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    along = (d[0] * dd[0] + d[1] * dd[1] + d[2] * dd[2]) / nn
    k = -B / nn
    hx = k * (dd[0] - along * d[0])
    hy = k * (dd[1] - along * d[1])
    hz = k * (dd[2] - along * d[2])
    tq = _cross(rho[0], rho[1], rho[2], hx, hy, hz)
    return (f[0] + hx, f[1] + hy, f[2] + hz), (t[0] + tq[0], t[1] + tq[1], t[2] + tq[2])


@njit(**_opts)
def deriv(
    y: np.ndarray, dp: np.ndarray, dv: np.ndarray, da: np.ndarray, P: np.ndarray,
    out: np.ndarray, lam: np.ndarray,
) -> None:  # fmt: skip
    """dy/dt into out; constraint multipliers into lam (tension_i = lam_i L_i)."""
    m = P[P_MASS]
    R = rot(y[3], y[4], y[5], y[6])
    wx, wy, wz = y[10], y[11], y[12]
    ww = _mv(R, wx, wy, wz)  # world angular velocity
    D1, C1, g1, rho1, dd1 = _cable(y, R, ww, dp, dv, da, P, 0)
    D2, C2, g2, rho2, dd2 = _cable(y, R, ww, dp, dv, da, P, 1)
    f = (0.0, 0.0, -m * P[P_G])
    tw = (0.0, 0.0, 0.0)
    if P[P_DAMP] > 0.0:
        f, tw = _damping(D1, dd1, rho1, P[P_C1], f, tw)
        f, tw = _damping(D2, dd2, rho2, P[P_C2], f, tw)
        # aerodynamic drag on the plate's centre of mass
        rp = _mv(R, P[P_BP], P[P_BP + 1], P[P_BP + 2])
        wr = _cross(ww[0], ww[1], ww[2], rp[0], rp[1], rp[2])
        bp = P[P_CP]
        px, py, pz = -bp * (y[7] + wr[0]), -bp * (y[8] + wr[1]), -bp * (y[9] + wr[2])
        tq = _cross(rp[0], rp[1], rp[2], px, py, pz)
        f = (f[0] + px, f[1] + py, f[2] + pz)
        tw = (tw[0] + tq[0], tw[1] + tq[1], tw[2] + tq[2])
    # unconstrained accelerations (body-frame Euler equations)
    tb = _mtv(R, tw[0], tw[1], tw[2])
    Iw = _m3(P, P_IB, wx, wy, wz)
    gyr = _cross(wx, wy, wz, Iw[0], Iw[1], Iw[2])
    a0 = (f[0] / m, f[1] / m, f[2] / m)
    al0 = _m3(P, P_IBI, tb[0] - gyr[0], tb[1] - gyr[1], tb[2] - gyr[2])
    # Schur complement: (J M^-1 J^T) lam = J acc0 - gamma
    A00, A01, A11, ic0, ic1 = _schur(m, P, D1, C1, D2, C2)
    r0 = (
        D1[0] * a0[0] + D1[1] * a0[1] + D1[2] * a0[2]
        + C1[0] * al0[0] + C1[1] * al0[1] + C1[2] * al0[2]
        - g1
    )  # fmt: skip
    r1 = (
        D2[0] * a0[0] + D2[1] * a0[1] + D2[2] * a0[2]
        + C2[0] * al0[0] + C2[1] * al0[1] + C2[2] * al0[2]
        - g2
    )  # fmt: skip
    det = A00 * A11 - A01 * A01
    l0 = (A11 * r0 - A01 * r1) / det
    l1 = (A00 * r1 - A01 * r0) / det
    lam[0] = l0
    lam[1] = l1
    out[0], out[1], out[2] = y[7], y[8], y[9]
    q0, q1, q2, q3 = y[3], y[4], y[5], y[6]
    # q' = q (x) (0, W) / 2 with W in the body frame
    out[3] = 0.5 * (-q1 * wx - q2 * wy - q3 * wz)
    out[4] = 0.5 * (q0 * wx + q2 * wz - q3 * wy)
    out[5] = 0.5 * (q0 * wy + q3 * wx - q1 * wz)
    out[6] = 0.5 * (q0 * wz + q1 * wy - q2 * wx)
    out[7] = a0[0] - (l0 * D1[0] + l1 * D2[0]) / m
    out[8] = a0[1] - (l0 * D1[1] + l1 * D2[1]) / m
    out[9] = a0[2] - (l0 * D1[2] + l1 * D2[2]) / m
    out[10] = al0[0] - (l0 * ic0[0] + l1 * ic1[0])
    out[11] = al0[1] - (l0 * ic0[1] + l1 * ic1[1])
    out[12] = al0[2] - (l0 * ic0[2] + l1 * ic1[2])


@njit(**_opts)
def constraint_error(y: np.ndarray, dp: np.ndarray, P: np.ndarray) -> tuple:
    """(|d_1| - L_1, |d_2| - L_2): cable length errors, m."""
    R = rot(y[3], y[4], y[5], y[6])
    D1, _ = _geom(y, R, dp, P, 0)
    D2, _ = _geom(y, R, dp, P, 1)
    return (
        np.sqrt(D1[0] ** 2 + D1[1] ** 2 + D1[2] ** 2) - dp[4],
        np.sqrt(D2[0] ** 2 + D2[1] ** 2 + D2[2] ** 2) - dp[5],
    )


@njit(**_opts)
def _geom(y, R, dp, P, i):
    off = P_B1 if i == 0 else P_B2
    b0, b1, b2 = P[off], P[off + 1], P[off + 2]
    rho = _mv(R, b0, b1, b2)
    d = (y[0] + rho[0] - dp[i], y[1] + rho[1] - dp[2 + i], y[2] + rho[2] - P[P_H])
    db = _mtv(R, d[0], d[1], d[2])
    return d, _cross(b0, b1, b2, db[0], db[1], db[2])


@njit(**_opts)
def project(y: np.ndarray, dp: np.ndarray, dv: np.ndarray, P: np.ndarray) -> None:
    """Move y back onto both cable constraints, positions then velocities.

    Mass-weighted minimal corrections (Gauss-Newton, two passes for positions).
    """
    m = P[P_MASS]
    for _ in range(2):
        R = rot(y[3], y[4], y[5], y[6])
        D1, C1 = _geom(y, R, dp, P, 0)
        D2, C2 = _geom(y, R, dp, P, 1)
        g0 = 0.5 * (D1[0] ** 2 + D1[1] ** 2 + D1[2] ** 2 - dp[4] ** 2)
        g1 = 0.5 * (D2[0] ** 2 + D2[1] ** 2 + D2[2] ** 2 - dp[5] ** 2)
        A00, A01, A11, ic0, ic1 = _schur(m, P, D1, C1, D2, C2)
        det = A00 * A11 - A01 * A01
        k0 = -(A11 * g0 - A01 * g1) / det
        k1 = -(A00 * g1 - A01 * g0) / det
        for j in range(3):
            y[j] += (k0 * D1[j] + k1 * D2[j]) / m
        # body-frame rotation vector th; q <- q (x) exp(th/2), renormalized
        h0 = 0.5 * (k0 * ic0[0] + k1 * ic1[0])
        h1 = 0.5 * (k0 * ic0[1] + k1 * ic1[1])
        h2 = 0.5 * (k0 * ic0[2] + k1 * ic1[2])
        q0, q1, q2, q3 = y[3], y[4], y[5], y[6]
        n0 = q0 - q1 * h0 - q2 * h1 - q3 * h2
        n1 = q1 + q0 * h0 + q2 * h2 - q3 * h1
        n2 = q2 + q0 * h1 + q3 * h0 - q1 * h2
        n3 = q3 + q0 * h2 + q1 * h1 - q2 * h0
        nrm = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
        y[3], y[4], y[5], y[6] = n0 / nrm, n1 / nrm, n2 / nrm, n3 / nrm
    # velocities: d_i . (v + w x rho_i - s_i') = L_i L_i'
    R = rot(y[3], y[4], y[5], y[6])
    D1, C1 = _geom(y, R, dp, P, 0)
    D2, C2 = _geom(y, R, dp, P, 1)
    e0 = (
        D1[0] * (y[7] - dv[0]) + D1[1] * (y[8] - dv[2]) + D1[2] * y[9]
        + C1[0] * y[10] + C1[1] * y[11] + C1[2] * y[12]
        - dp[4] * dv[4]
    )  # fmt: skip
    e1 = (
        D2[0] * (y[7] - dv[1]) + D2[1] * (y[8] - dv[3]) + D2[2] * y[9]
        + C2[0] * y[10] + C2[1] * y[11] + C2[2] * y[12]
        - dp[5] * dv[5]
    )  # fmt: skip
    A00, A01, A11, ic0, ic1 = _schur(m, P, D1, C1, D2, C2)
    det = A00 * A11 - A01 * A01
    k0 = -(A11 * e0 - A01 * e1) / det
    k1 = -(A00 * e1 - A01 * e0) / det
    for j in range(3):
        y[7 + j] += (k0 * D1[j] + k1 * D2[j]) / m
    y[10] += k0 * ic0[0] + k1 * ic1[0]
    y[11] += k0 * ic0[1] + k1 * ic1[1]
    y[12] += k0 * ic0[2] + k1 * ic1[2]


@njit(**_opts)
def rk4_step(
    y: np.ndarray, dp: np.ndarray, dv: np.ndarray, da: np.ndarray, h: float, P: np.ndarray,
    work: np.ndarray, lam_out: np.ndarray,
) -> tuple:  # fmt: skip
    """One RK4 step of length h with drive accelerations da held constant.

    Advances y, dp, dv in place, projects y onto the constraints, and returns
    (status, pre-projection constraint error in m). lam_out gets the multipliers
    at the start of the step.
    """
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    yt = work[4]
    dps = work[5]
    dvs = work[6]
    lam = work[7]
    deriv(y, dp, dv, da, P, k1, lam_out)
    minlam = min(lam_out[0], lam_out[1])
    for stage in range(3):
        tau = 0.5 * h if stage < 2 else h
        kin = k1 if stage == 0 else (k2 if stage == 1 else k3)
        kout = k2 if stage == 0 else (k3 if stage == 1 else k4)
        for j in range(13):
            yt[j] = y[j] + tau * kin[j]
        for j in range(6):
            dps[j] = dp[j] + dv[j] * tau + 0.5 * da[j] * tau * tau
            dvs[j] = dv[j] + da[j] * tau
        deriv(yt, dps, dvs, da, P, kout, lam)
        minlam = min(minlam, lam[0], lam[1])
    for j in range(13):
        y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    for j in range(6):
        dp[j] += dv[j] * h + 0.5 * da[j] * h * h
        dv[j] += da[j] * h
    for j in range(13):
        if not np.isfinite(y[j]):
            return STATUS_FAULT, np.inf
    err = constraint_error(y, dp, P)
    drift = max(abs(err[0]), abs(err[1]))
    project(y, dp, dv, P)
    if minlam <= 0.0:
        return STATUS_SLACK, drift
    return STATUS_OK, drift


@njit(**_opts)
def rk4_steps(
    y: np.ndarray, dp: np.ndarray, dv: np.ndarray, accels: np.ndarray, h: float,
    P: np.ndarray, work: np.ndarray, lam_out: np.ndarray,
) -> tuple:  # fmt: skip
    """rk4_step for each row of accels (n x 6) in turn, stopping at the first step that
    is not ok. Returns (steps taken, status of the last, largest drift)."""
    status, drift = STATUS_OK, 0.0
    for k in range(accels.shape[0]):
        status, dr = rk4_step(y, dp, dv, accels[k], h, P, work, lam_out)
        drift = max(drift, dr)
        if status != STATUS_OK:
            return k + 1, status, drift
    return accels.shape[0], status, drift


@njit(**_opts)
def pose_now(y: np.ndarray, dp: np.ndarray, pts: np.ndarray, z_top: float, out: np.ndarray):
    """geometry.crane_pose at one instant, compiled (the live crane's 30 Hz snapshots).
    pts: body-frame hook 1, hook 2, end 1, end 2 (4 x 3). out (28): the rotation matrix
    (9, row-major), hook 1, hook 2, end 1, end 2 (3 each, world), then theta_1,
    theta_2, phi_1, phi_2, beta, gamma, psi (rad), as crane_pose defines them."""
    R = rot(y[3], y[4], y[5], y[6])
    for j in range(9):
        out[j] = R[j]
    for n in range(4):
        r = _mv(R, pts[n, 0], pts[n, 1], pts[n, 2])
        for j in range(3):
            out[9 + 3 * n + j] = y[j] + r[j]
    for n in range(2):  # cable n: hook minus its top (bridge drive n, trolley drive 2 + n)
        dx = out[9 + 3 * n] - dp[n]
        dy = out[10 + 3 * n] - dp[2 + n]
        dz = out[11 + 3 * n] - z_top
        out[21 + n] = np.arctan2(dy, -dz)  # theta
        out[23 + n] = np.arctan2(dx, -dz)  # phi
    # R = Rz(gamma) Rx(beta) Ry(psi), body y the hook line (geometry.payload_angles)
    beta = np.arcsin(min(1.0, max(-1.0, R[7])))
    gamma = np.arctan2(-R[1], R[4])
    cg, sg = np.cos(gamma), np.sin(gamma)
    out[25] = beta
    out[26] = gamma
    out[27] = np.arctan2(cg * R[2] + sg * R[5], cg * R[0] + sg * R[3])


@njit(**_opts)
def hook_positions(y: np.ndarray, P: np.ndarray) -> tuple:
    R = rot(y[3], y[4], y[5], y[6])
    r1 = _mv(R, P[P_B1], P[P_B1 + 1], P[P_B1 + 2])
    r2 = _mv(R, P[P_B2], P[P_B2 + 1], P[P_B2 + 2])
    return (y[0] + r1[0], y[1] + r1[1], y[2] + r1[2], y[0] + r2[0], y[1] + r2[1], y[2] + r2[2])


@njit(**_opts)
def _record(out, row, t, y, dp, dv, lam, P):
    out[row, C_T] = t
    for j in range(13):
        out[row, C_R + j] = y[j]
    for j in range(6):
        out[row, C_DP + j] = dp[j]
        out[row, C_DV + j] = dv[j]
    out[row, C_TEN] = lam[0] * dp[4]
    out[row, C_TEN + 1] = lam[1] * dp[5]
    hp = hook_positions(y, P)
    for j in range(3):
        out[row, C_H1 + j] = hp[j]
        out[row, C_H2 + j] = hp[3 + j]


@njit(**_opts)
def simulate_segments(
    y: np.ndarray, dp: np.ndarray, dv: np.ndarray, seg_t: np.ndarray, seg_acc: np.ndarray,
    h_max: float, P: np.ndarray, out: np.ndarray, record_every: int,
) -> tuple:  # fmt: skip
    """Integrate through piecewise-constant drive accelerations.

    Segment k spans [seg_t[k], seg_t[k+1]) with accelerations seg_acc[k]; each is
    cut into equal steps of at most h_max, so steps land on every switch time.
    Records every `record_every`-th step (and the first state) into out.
    Returns (rows written, status, max pre-projection drift, steps taken).
    """
    work = np.zeros((8, 13))
    lam = np.zeros(2)
    da = np.zeros(6)
    deriv(y, dp, dv, da, P, work[0], lam)
    _record(out, 0, seg_t[0], y, dp, dv, lam, P)
    row = 1
    steps = 0
    drift = 0.0
    status = STATUS_OK
    for k in range(seg_acc.shape[0]):
        span = seg_t[k + 1] - seg_t[k]
        if span <= 0.0:
            continue
        n = int(np.ceil(span / h_max - 1e-9))
        h = span / n
        for j in range(6):
            da[j] = seg_acc[k, j]
        for i in range(n):
            status, dr = rk4_step(y, dp, dv, da, h, P, work, lam)
            steps += 1
            if dr > drift:
                drift = dr
            last = k == seg_acc.shape[0] - 1 and i == n - 1
            if (steps % record_every == 0 or last or status != STATUS_OK) and row < out.shape[0]:
                _record(out, row, seg_t[k] + (i + 1) * h, y, dp, dv, lam, P)
                row += 1
            if status != STATUS_OK:
                return row, status, drift, steps
    return row, status, drift, steps
