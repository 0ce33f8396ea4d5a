"""An independent reference for the plant bench: scipy's DOP853 (rtol = atol = 1e-12) on
the same equations of motion (plant.kernel.deriv), segment by segment, no projection.

The error of a fixed-step run is then measured against an adaptive 8th-order method,
not against the same RK4 at a finer step.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from plant import CraneConfig
from plant import kernel as K  # noqa: N812
from plant.sim import pack_params, rest_state


def dop853_hooks(
    c: CraneConfig, seg_t: np.ndarray, seg_acc: np.ndarray, t_eval: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """(hook 1, hook 2 at t_eval, largest cable-length error m) under drive accelerations
    seg_acc[k] held on [seg_t[k], seg_t[k + 1])."""
    P = pack_params(c)
    y, dp, dv = (np.array(x, float) for x in rest_state(c))
    out, lam = np.zeros(13), np.zeros(2)
    h1 = np.full((t_eval.size, 3), np.nan)
    h2 = np.full((t_eval.size, 3), np.nan)
    drift = 0.0
    for k in range(seg_t.size - 1):
        t0, t1, da = float(seg_t[k]), float(seg_t[k + 1]), np.asarray(seg_acc[k], float)
        dp0, dv0 = dp.copy(), dv.copy()

        def rhs(t: float, Y: np.ndarray, t0=t0, dp0=dp0, dv0=dv0, da=da) -> np.ndarray:
            s = t - t0
            K.deriv(Y, dp0 + dv0 * s + 0.5 * da * s * s, dv0 + da * s, da, P, out, lam)
            return out.copy()

        sol = solve_ivp(
            rhs, (t0, t1), y, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True
        )
        # recorded times carry rounding (60.000000000002): a hair past the end is the end
        last = k == seg_t.size - 2
        sel = (t_eval >= t0 - 1e-9) & ((t_eval <= t1) | (last & (t_eval <= t1 + 1e-6)))
        for i in np.flatnonzero(sel):
            hp = K.hook_positions(sol.sol(min(max(t_eval[i], t0), t1)), P)
            h1[i], h2[i] = hp[:3], hp[3:]
        y = sol.y[:, -1].copy()
        s = t1 - t0
        dp, dv = dp0 + dv0 * s + 0.5 * da * s * s, dv0 + da * s
        err = K.constraint_error(y, dp, P)
        drift = max(drift, abs(err[0]), abs(err[1]))
    return h1, h2, drift
