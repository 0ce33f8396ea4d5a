"""Bounded nonlinear least squares for the modal fit: Levenberg-Marquardt with
Marquardt's diagonal scaling, an active set at the bounds, and a forward-difference
Jacobian.

Ours, not scipy.optimize.least_squares: importing scipy.optimize cost `dualhoist
identify` about 0.3 s of its 2.3 s (on top of scipy.linalg, which numba loads anyway),
and the modal fit has 2-12 parameters, well inside the few lines below. The damping update is
Nielsen's (IMM report, 1999: mu *= max(1/3, 1 - (2 rho - 1)^3), else mu *= nu, nu *= 2).
It stops, as MINPACK does, on a small relative drop in cost (ftol), a small relative
step (xtol) or a gradient orthogonal to the residual (gtol: the largest cosine between
a free Jacobian column and the residual), each at 1e-8. tests/test_lsq.py holds it to
scipy's answer on the modal fit's own problems.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

EPS = np.finfo(float).eps
FTOL = XTOL = GTOL = 1e-8


@dataclass(frozen=True)
class LsqResult:
    x: np.ndarray
    fun: np.ndarray  # residuals at x
    jac: np.ndarray  # their Jacobian at x (forward differences)
    cost: float  # 0.5 * |fun|^2, as scipy defines it
    nfev: int
    status: str  # "ftol", "xtol", "gtol" or "max_nfev"


def jacobian(fun: Callable, x: np.ndarray, f: np.ndarray, lo: np.ndarray,
             hi: np.ndarray) -> np.ndarray:  # fmt: skip
    """Forward differences, each step sqrt(eps) * max(1, |x|) and turned back at a
    bound it would cross (scipy's '2-point' step)."""
    J = np.empty((f.size, x.size))
    for j in range(x.size):
        h = np.sqrt(EPS) * max(1.0, abs(x[j]))
        if x[j] + h > hi[j]:
            h = -h
        xh = x.copy()
        xh[j] += h
        J[:, j] = (fun(xh) - f) / (xh[j] - x[j])
    return J


def bounded_lsq(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, lo: np.ndarray,
                hi: np.ndarray, max_nfev: int | None = None) -> LsqResult:  # fmt: skip
    """min 0.5 |fun(x)|^2 over lo <= x <= hi, from x0 (clipped into the box)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    x = np.clip(np.asarray(x0, float), lo, hi)
    n = x.size
    max_nfev = max_nfev or 100 * n * (n + 1)  # scipy's default counts the Jacobian's too
    f = fun(x)
    cost = 0.5 * float(f @ f)
    J = jacobian(fun, x, f, lo, hi)
    nfev, mu, nu, status = 1 + n, 0.0, 2.0, "max_nfev"
    while nfev < max_nfev:
        g = J.T @ f
        # a parameter at a bound that the descent direction pushes out stays there
        free = ~(((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0)))
        Jf = J[:, free]
        A = Jf.T @ Jf
        d = np.maximum(np.diag(A), EPS)
        f_norm = max(np.sqrt(2 * cost), EPS)
        if not free.any() or np.max(np.abs(g[free]) / np.sqrt(d)) <= GTOL * f_norm:
            status = "gtol"
            break
        mu = mu or 1e-3  # dimensionless: it multiplies A's own diagonal
        while nfev < max_nfev:
            try:
                step = np.linalg.solve(A + mu * np.diag(d), -g[free])
            except np.linalg.LinAlgError:
                step = -g[free] / (mu * d)
            p = np.zeros(n)
            p[free] = step
            x_new = np.clip(x + p, lo, hi)
            p = x_new - x
            f_new = fun(x_new)
            nfev += 1
            cost_new = 0.5 * float(f_new @ f_new)
            Jp = J @ p
            predicted = -float(g @ p) - 0.5 * float(Jp @ Jp)
            rho = (cost - cost_new) / predicted if predicted > 0 else -1.0
            if rho > 1e-4:
                mu *= max(1 / 3, 1 - (2 * rho - 1) ** 3)
                nu = 2.0
                small_f = cost - cost_new <= FTOL * cost and rho > 0.25  # a step the
                # model predicted well, not one the damping cut short
                small_x = np.linalg.norm(p) <= XTOL * (XTOL + np.linalg.norm(x))
                x, f, cost = x_new, f_new, cost_new
                J = jacobian(fun, x, f, lo, hi)
                nfev += n
                if small_f or small_x:
                    status = "ftol" if small_f else "xtol"
                    return LsqResult(x, f, J, cost, nfev, status)
                break
            if np.linalg.norm(p) <= XTOL * (XTOL + np.linalg.norm(x)):
                return LsqResult(x, f, J, cost, nfev, "xtol")  # no step left that helps
            mu *= nu
            nu *= 2.0
    return LsqResult(x, f, J, cost, nfev, status)
