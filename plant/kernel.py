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
def rot(q0, q1, q2, q3):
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
def deriv(y, dp, dv, da, P, out, lam):
    """dy/dt into out; constraint multipliers into lam (tension_i = lam_i L_i)."""
    m = P[P_MASS]
    R = rot(y[3], y[4], y[5], y[6])
    wx, wy, wz = y[10], y[11], y[12]
    ww = _mv(R, wx, wy, wz)  # world angular velocity
    H = P[P_H]
    # external force and world torque about the COM
    fx, fy, fz = 0.0, 0.0, -m * P[P_G]
    tx, ty, tz = 0.0, 0.0, 0.0
    # per-cable quantities
    dvec = np.empty(6)
    cvec = np.empty(6)
    gam = np.empty(2)
    for i in range(2):
        off = P_B1 if i == 0 else P_B2
        rho = _mv(R, P[off], P[off + 1], P[off + 2])
        sx, sy, sz = dp[i], dp[2 + i], H
        svx, svy = dv[i], dv[2 + i]
        sax, say = da[i], da[2 + i]
        Lc, Lv, La = dp[4 + i], dv[4 + i], da[4 + i]
        d0 = y[0] + rho[0] - sx
        d1 = y[1] + rho[1] - sy
        d2 = y[2] + rho[2] - sz
        wr = _cross(ww[0], ww[1], ww[2], rho[0], rho[1], rho[2])
        dd0 = y[7] + wr[0] - svx
        dd1 = y[8] + wr[1] - svy
        dd2 = y[9] + wr[2]
        wwr = _cross(ww[0], ww[1], ww[2], wr[0], wr[1], wr[2])
        gam[i] = (
            Lv * Lv
            + Lc * La
            - (dd0 * dd0 + dd1 * dd1 + dd2 * dd2)
            - (d0 * wwr[0] + d1 * wwr[1] + d2 * wwr[2])
            + (d0 * sax + d1 * say)
        )
        db = _mtv(R, d0, d1, d2)
        bi = (P[off], P[off + 1], P[off + 2])
        c = _cross(bi[0], bi[1], bi[2], db[0], db[1], db[2])
        dvec[3 * i], dvec[3 * i + 1], dvec[3 * i + 2] = d0, d1, d2
        cvec[3 * i], cvec[3 * i + 1], cvec[3 * i + 2] = c[0], c[1], c[2]
        if P[P_DAMP] > 0.0:
            # viscous cable-trolley damping: force -B/L^2 times the hook's velocity
            # across the cable (torque B * cable rate at the trolley, massless cable)
            B = P[P_C1] if i == 0 else P[P_C2]
            nn = d0 * d0 + d1 * d1 + d2 * d2
            along = (d0 * dd0 + d1 * dd1 + d2 * dd2) / nn
            k = -B / nn
            hx = k * (dd0 - along * d0)
            hy = k * (dd1 - along * d1)
            hz = k * (dd2 - along * d2)
            fx += hx
            fy += hy
            fz += hz
            t = _cross(rho[0], rho[1], rho[2], hx, hy, hz)
            tx += t[0]
            ty += t[1]
            tz += t[2]
    if P[P_DAMP] > 0.0:
        # aerodynamic drag on the plate's centre of mass
        rp = _mv(R, P[P_BP], P[P_BP + 1], P[P_BP + 2])
        wr = _cross(ww[0], ww[1], ww[2], rp[0], rp[1], rp[2])
        bp = P[P_CP]
        px, py, pz = -bp * (y[7] + wr[0]), -bp * (y[8] + wr[1]), -bp * (y[9] + wr[2])
        fx += px
        fy += py
        fz += pz
        t = _cross(rp[0], rp[1], rp[2], px, py, pz)
        tx += t[0]
        ty += t[1]
        tz += t[2]
    # unconstrained accelerations (body-frame Euler equations)
    tb = _mtv(R, tx, ty, tz)
    Iw = _m3(P, P_IB, wx, wy, wz)
    gyr = _cross(wx, wy, wz, Iw[0], Iw[1], Iw[2])
    a0 = (fx / m, fy / m, fz / m)
    al0 = _m3(P, P_IBI, tb[0] - gyr[0], tb[1] - gyr[1], tb[2] - gyr[2])
    # Schur complement: (J M^-1 J^T) lam = J acc0 - gamma
    ic0 = _m3(P, P_IBI, cvec[0], cvec[1], cvec[2])
    ic1 = _m3(P, P_IBI, cvec[3], cvec[4], cvec[5])
    A00 = (dvec[0] ** 2 + dvec[1] ** 2 + dvec[2] ** 2) / m + (
        cvec[0] * ic0[0] + cvec[1] * ic0[1] + cvec[2] * ic0[2]
    )
    A11 = (dvec[3] ** 2 + dvec[4] ** 2 + dvec[5] ** 2) / m + (
        cvec[3] * ic1[0] + cvec[4] * ic1[1] + cvec[5] * ic1[2]
    )
    A01 = (dvec[0] * dvec[3] + dvec[1] * dvec[4] + dvec[2] * dvec[5]) / m + (
        cvec[0] * ic1[0] + cvec[1] * ic1[1] + cvec[2] * ic1[2]
    )
    r0 = (
        dvec[0] * a0[0] + dvec[1] * a0[1] + dvec[2] * a0[2]
        + cvec[0] * al0[0] + cvec[1] * al0[1] + cvec[2] * al0[2]
        - gam[0]
    )  # fmt: skip
    r1 = (
        dvec[3] * a0[0] + dvec[4] * a0[1] + dvec[5] * a0[2]
        + cvec[3] * al0[0] + cvec[4] * al0[1] + cvec[5] * al0[2]
        - gam[1]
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
    out[7] = a0[0] - (l0 * dvec[0] + l1 * dvec[3]) / m
    out[8] = a0[1] - (l0 * dvec[1] + l1 * dvec[4]) / m
    out[9] = a0[2] - (l0 * dvec[2] + l1 * dvec[5]) / m
    out[10] = al0[0] - (l0 * ic0[0] + l1 * ic1[0])
    out[11] = al0[1] - (l0 * ic0[1] + l1 * ic1[1])
    out[12] = al0[2] - (l0 * ic0[2] + l1 * ic1[2])


@njit(**_opts)
def constraint_error(y, dp, P):
    """(|d_1| - L_1, |d_2| - L_2): cable length errors, m."""
    R = rot(y[3], y[4], y[5], y[6])
    e = np.empty(2)
    for i in range(2):
        off = P_B1 if i == 0 else P_B2
        rho = _mv(R, P[off], P[off + 1], P[off + 2])
        d0 = y[0] + rho[0] - dp[i]
        d1 = y[1] + rho[1] - dp[2 + i]
        d2 = y[2] + rho[2] - P[P_H]
        e[i] = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - dp[4 + i]
    return e


@njit(**_opts)
def project(y, dp, dv, P):
    """Move y back onto both cable constraints, positions then velocities.

    Mass-weighted minimal corrections (Gauss-Newton, two passes for positions).
    """
    m = P[P_MASS]
    for _ in range(2):
        R = rot(y[3], y[4], y[5], y[6])
        D = np.empty(6)
        C = np.empty(6)
        g = np.empty(2)
        for i in range(2):
            off = P_B1 if i == 0 else P_B2
            bi = (P[off], P[off + 1], P[off + 2])
            rho = _mv(R, bi[0], bi[1], bi[2])
            d0 = y[0] + rho[0] - dp[i]
            d1 = y[1] + rho[1] - dp[2 + i]
            d2 = y[2] + rho[2] - P[P_H]
            g[i] = 0.5 * (d0 * d0 + d1 * d1 + d2 * d2 - dp[4 + i] ** 2)
            db = _mtv(R, d0, d1, d2)
            c = _cross(bi[0], bi[1], bi[2], db[0], db[1], db[2])
            D[3 * i], D[3 * i + 1], D[3 * i + 2] = d0, d1, d2
            C[3 * i], C[3 * i + 1], C[3 * i + 2] = c[0], c[1], c[2]
        ic0 = _m3(P, P_IBI, C[0], C[1], C[2])
        ic1 = _m3(P, P_IBI, C[3], C[4], C[5])
        A00 = (
            (D[0] ** 2 + D[1] ** 2 + D[2] ** 2) / m + C[0] * ic0[0] + C[1] * ic0[1] + C[2] * ic0[2]
        )
        A11 = (
            (D[3] ** 2 + D[4] ** 2 + D[5] ** 2) / m + C[3] * ic1[0] + C[4] * ic1[1] + C[5] * ic1[2]
        )
        A01 = (
            (D[0] * D[3] + D[1] * D[4] + D[2] * D[5]) / m
            + C[0] * ic1[0]
            + C[1] * ic1[1]
            + C[2] * ic1[2]
        )
        det = A00 * A11 - A01 * A01
        k0 = -(A11 * g[0] - A01 * g[1]) / det
        k1 = -(A00 * g[1] - A01 * g[0]) / det
        for j in range(3):
            y[j] += (k0 * D[j] + k1 * D[3 + j]) / m
        # body-frame rotation vector th; q <- q (x) exp(th/2)
        th0 = k0 * ic0[0] + k1 * ic1[0]
        th1 = k0 * ic0[1] + k1 * ic1[1]
        th2 = k0 * ic0[2] + k1 * ic1[2]
        q0, q1, q2, q3 = y[3], y[4], y[5], y[6]
        h0, h1, h2 = 0.5 * th0, 0.5 * th1, 0.5 * th2
        n0 = q0 - q1 * h0 - q2 * h1 - q3 * h2
        n1 = q1 + q0 * h0 + q2 * h2 - q3 * h1
        n2 = q2 + q0 * h1 + q3 * h0 - q1 * h2
        n3 = q3 + q0 * h2 + q1 * h1 - q2 * h0
        nrm = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
        y[3], y[4], y[5], y[6] = n0 / nrm, n1 / nrm, n2 / nrm, n3 / nrm
    # velocities: d_i . (v + w x rho_i - s_i') = L_i L_i'
    R = rot(y[3], y[4], y[5], y[6])
    D = np.empty(6)
    C = np.empty(6)
    e = np.empty(2)
    for i in range(2):
        off = P_B1 if i == 0 else P_B2
        bi = (P[off], P[off + 1], P[off + 2])
        rho = _mv(R, bi[0], bi[1], bi[2])
        d0 = y[0] + rho[0] - dp[i]
        d1 = y[1] + rho[1] - dp[2 + i]
        d2 = y[2] + rho[2] - P[P_H]
        db = _mtv(R, d0, d1, d2)
        c = _cross(bi[0], bi[1], bi[2], db[0], db[1], db[2])
        D[3 * i], D[3 * i + 1], D[3 * i + 2] = d0, d1, d2
        C[3 * i], C[3 * i + 1], C[3 * i + 2] = c[0], c[1], c[2]
        e[i] = (
            d0 * (y[7] - dv[i]) + d1 * (y[8] - dv[2 + i]) + d2 * y[9]
            + c[0] * y[10] + c[1] * y[11] + c[2] * y[12]
            - dp[4 + i] * dv[4 + i]
        )  # fmt: skip
    ic0 = _m3(P, P_IBI, C[0], C[1], C[2])
    ic1 = _m3(P, P_IBI, C[3], C[4], C[5])
    A00 = (D[0] ** 2 + D[1] ** 2 + D[2] ** 2) / m + C[0] * ic0[0] + C[1] * ic0[1] + C[2] * ic0[2]
    A11 = (D[3] ** 2 + D[4] ** 2 + D[5] ** 2) / m + C[3] * ic1[0] + C[4] * ic1[1] + C[5] * ic1[2]
    A01 = (
        (D[0] * D[3] + D[1] * D[4] + D[2] * D[5]) / m
        + C[0] * ic1[0]
        + C[1] * ic1[1]
        + C[2] * ic1[2]
    )
    det = A00 * A11 - A01 * A01
    k0 = -(A11 * e[0] - A01 * e[1]) / det
    k1 = -(A00 * e[1] - A01 * e[0]) / det
    for j in range(3):
        y[7 + j] += (k0 * D[j] + k1 * D[3 + j]) / m
    y[10] += k0 * ic0[0] + k1 * ic1[0]
    y[11] += k0 * ic0[1] + k1 * ic1[1]
    y[12] += k0 * ic0[2] + k1 * ic1[2]


@njit(**_opts)
def rk4_step(y, dp, dv, da, h, P, work, lam_out):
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
    dps = work[5][:6]
    dvs = work[6][:6]
    lam = work[7][:2]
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
def hook_positions(y, P):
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
def simulate_segments(y, dp, dv, seg_t, seg_acc, h_max, P, out, record_every):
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
