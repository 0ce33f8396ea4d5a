"""The live drive chain, compiled: for every channel the operator's command -> rate limit
-> streaming shaper -> servo, then the separation guard, for many ticks in one call.

The drives are kinematic (the payload never pushes back on them), so the chain runs
ahead of the plant: it integrates the drives itself, by the plant's own rule, and hands
the plant a table of accelerations (plant.Simulator.run_steps). One call per wake of
the physics thread replaces a Python pass per tick: at 1 kHz the Python chain cost most
of the thread's CPU. AxisChannel (channels.py) owns each channel's arrays and says the
rules in words; this module only advances them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# a channel's float state
LIMITED, SHAPED, AMAX, VMAX, LOWER, UPPER = range(6)
# a channel's int state: e-stop braking, shaper in, next profile sample, profile length,
# the plant drive it commands
STOPPING, SHAPING, PPOS, PLEN, DRIVE = range(5)
N_FLOAT, N_INT = 6, 5

_opts = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_opts)
def push(ints, floats, buf, sums, tm, tw0, tw1, u):
    """StreamingShaper.step on its state arrays (layout in shapers.streaming)."""
    k = ints[0]
    size = ints[2]
    buf[k % size] = u
    floats[0] += u
    sums[k % size] = floats[0]
    if u != 0.0:
        ints[1] = k
    out = 0.0
    for j in range(tm.shape[0]):
        i = k - tm[j]
        if i >= 0:
            out += tw0[j] * buf[i % size]
            if i >= 1 and tw1[j] != 0.0:
                out += tw1[j] * buf[(i - 1) % size]
    ints[0] = k + 1
    return out


@njit(**_opts)
def pending(ints, floats, buf, sums, tm, tw0, tw1):
    """StreamingShaper.pending(0) on its state arrays: the sum of every output still to
    come from the samples already pushed (the live snapshot asks 30 times a second)."""
    k, size, total = ints[0], ints[2], floats[0]
    out = 0.0
    for j in range(tm.shape[0]):
        for n, w in ((tm[j], tw0[j]), (tm[j] + 1, tw1[j])):
            if n <= 0 or k == 0:
                continue
            out += w * (total if n >= k else total - sums[(k - 1 - n) % size])
    return out


@njit(**_opts)
def _reset(ints, floats, buf, sums):
    """StreamingShaper.reset in place."""
    buf[:] = 0.0
    sums[:] = 0.0
    ints[0] = 0
    ints[1] = -ints[2]
    floats[0] = 0.0


@njit(**_opts)
def accel_at(v_cmd, h, x, v, a_max, v_max, lower, upper):
    """plant.drives.AxisServo.accel_at: follow v_cmd within the limits, braking when the
    travel left could no longer absorb a full-deceleration stop."""
    v_cmd = max(-v_max, min(v_max, v_cmd))
    a = max(-a_max, min(a_max, (v_cmd - v) / h))
    v1 = v + a * h
    x1 = x + v * h + 0.5 * a * h * h
    stop = v1 * v1 / (2 * a_max) + abs(v1) * h
    if (v1 > 0 and upper - x1 < stop) or (v1 < 0 and x1 - lower < stop):
        a = max(-a_max, min(a_max, -v / h))
    return a


@njit(**_opts)
def _channel_step(held, f, s, prof, fi, ff, buf, sums, tm, tw0, tw1, x, v, h):
    """One tick of one channel (AxisChannel's rules); returns the drive acceleration."""
    if (held == 0 and v == 0.0 and f[LIMITED] == 0.0 and s[PPOS] >= s[PLEN]
            and s[STOPPING] == 0 and fi[0] - fi[1] >= fi[2]):  # fmt: skip
        # at rest with nothing commanded or pending (the shaper's history all zero)
        f[SHAPED] = 0.0
        return 0.0
    if s[STOPPING] != 0:
        a = accel_at(0.0, h, x, v, f[AMAX], f[VMAX], f[LOWER], f[UPPER])
        if v == 0.0 and a == 0.0:
            s[STOPPING] = 0
        return a
    if s[PPOS] < s[PLEN]:
        f[LIMITED] = prof[s[PPOS]]
        s[PPOS] += 1
    else:
        target = held * f[VMAX]
        dv = f[AMAX] * h
        f[LIMITED] += max(-dv, min(dv, target - f[LIMITED]))
    shaped = push(fi, ff, buf, sums, tm, tw0, tw1, f[LIMITED])
    f[SHAPED] = shaped if s[SHAPING] != 0 else f[LIMITED]
    return accel_at(f[SHAPED], h, x, v, f[AMAX], f[VMAX], f[LOWER], f[UPPER])


@njit(**_opts)
def run_chain(held, F, S, PROF, FI, FF, BUF, SUMS, TM, TW0, TW1, dp, dv, h, guard, guarded, acc):
    """acc.shape[0] ticks of every channel: row k of acc gets the drive accelerations of
    tick k (plant AXES order; the bridge's two ends together). Channel c (tuples of its
    arrays, index c) holds direction held[c]. dp, dv: the drives now (not changed).
    guard: (minimum trolley separation, payload length, largest reach); guarded: the
    channels of drives 2-5 (trolleys, hoists), which the guard brakes together."""
    x = dp.copy()
    v = dv.copy()
    for k in range(acc.shape[0]):
        row = acc[k]
        row[:] = 0.0
        for c in range(len(F)):
            d = S[c][DRIVE]
            vc = v[d]
            if abs(vc) < 1e-12:
                vc = 0.0
            row[d] = _channel_step(held[c], F[c], S[c], PROF[c], FI[c], FF[c], BUF[c],
                                   SUMS[c], TM[c], TW0[c], TW1[c], x[d], vc, h)  # fmt: skip
        row[1] = row[0]  # one rigid bridge: both ends move together
        if (row[2] != 0.0 or row[3] != 0.0 or row[4] != 0.0 or row[5] != 0.0
                or v[2] != 0.0 or v[3] != 0.0 or v[4] != 0.0 or v[5] != 0.0):  # fmt: skip
            _guard(row, x, v, h, guard, guarded, F, S, FI, FF, BUF, SUMS)
        for j in range(6):  # the plant's own drive update (plant.kernel.rk4_step)
            x[j] += v[j] * h + 0.5 * row[j] * h * h
            v[j] += row[j] * h


@njit(**_opts)
def _guard(row, x, v, h, guard, guarded, F, S, FI, FF, BUF, SUMS):
    """Brake trolleys and hoists before the four-bar runs out of reach: the minimum
    trolley separation, and reach |sep - L| / (L1 + L2) <= guard[2], both checked on
    where the axes would stop if braked after this step."""
    stops = np.empty(4)
    for n in range(4):
        i = n + 2
        a_max = F[guarded[n]][AMAX]
        v1 = v[i] + row[i] * h
        x1 = x[i] + v[i] * h + 0.5 * row[i] * h * h
        stops[n] = x1 + v1 * abs(v1) / (2 * a_max) + v1 * h
    y1, y2, l1, l2 = stops[0], stops[1], stops[2], stops[3]
    now_reach = abs(x[3] - x[2] - guard[1]) / (x[4] + x[5])
    reach = abs(y2 - y1 - guard[1]) / (l1 + l2)
    too_close = y2 - y1 < guard[0] and (v[3] - v[2] + (row[3] - row[2]) * h < 0)
    if too_close or (reach > guard[2] and reach > now_reach):
        for n in range(4):
            i, c = n + 2, guarded[n]
            a_max = F[c][AMAX]
            row[i] = max(-a_max, min(a_max, -v[i] / h))
            # the channel learns it was stopped: its command forgotten
            S[c][PPOS] = S[c][PLEN]
            F[c][LIMITED] = 0.0
            F[c][SHAPED] = 0.0
            _reset(FI[c], FF[c], BUF[c], SUMS[c])


def new_state() -> tuple[np.ndarray, np.ndarray]:
    """A channel's float and int state arrays, zeroed."""
    return np.zeros(N_FLOAT), np.zeros(N_INT, np.int64)
