"""Selective Mode Amplification shapers (Miller 2015, ch. 2).

Unity-magnitude impulses A_i = (-1)^(i+1) (odd count, so they sum to 1) that
suppress some modes (V_j <= bound, often 0) and amplify one (V_a >= bound), of
minimum duration. Seeded by the convolution of UM-ZV shapers for the suppressed
modes with a UM-MV shaper for the amplified mode, then solved with SLSQP over the
impulse gaps for fewer impulses and a shorter duration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .closed_form import convolve_all, ummv_shaper, umzv_shaper
from .sequence import ImpulseSequence
from .vibration import TWO_PI, check_mode, residual_vibration

MIN_GAP_S = 1e-3  # keeps neighbouring +1/-1 impulses from cancelling
FEAS_TOL = 1e-6


@dataclass(frozen=True)
class Mode:
    """A mode to constrain: natural frequency (Hz), damping, bound on V."""

    freq_hz: float
    zeta: float = 0.0
    bound: float | None = None

    def __post_init__(self) -> None:
        check_mode(self.freq_hz, self.zeta)
        if self.bound is not None and (not np.isfinite(self.bound) or self.bound < 0):
            raise ValueError(f"a mode's V bound must be >= 0, got {self.bound!r}")


@dataclass(frozen=True)
class SmaResult:
    shaper: ImpulseSequence
    initial_guess: ImpulseSequence
    va_initial: float  # V_a0: V of the initial guess at the amplified mode
    va_target: float


def sma_initial_guess(suppress: list[Mode], amplify: Mode) -> ImpulseSequence:
    """UM-ZV for each suppressed mode convolved with UM-MV for the amplified one."""
    parts = [umzv_shaper(m.freq_hz, m.zeta) for m in suppress]
    parts.append(ummv_shaper(amplify.freq_hz, amplify.zeta))
    return convolve_all(parts)


def _cs_grad(t: np.ndarray, m: Mode) -> tuple[np.ndarray, np.ndarray]:
    """(C, S) scaled by exp(-zeta w t_n), and their 2 x n gradient in the times."""
    w = TWO_PI * m.freq_hz
    zw, wd = m.zeta * w, w * np.sqrt(1 - m.zeta**2)
    a = (-1.0) ** np.arange(t.size)
    e = a * np.exp(zw * (t - t[-1]))
    co, si = e * np.cos(wd * t), e * np.sin(wd * t)
    cs = np.array([co.sum(), si.sum()])
    grad = np.vstack([zw * co - wd * si, zw * si + wd * co])
    grad[:, -1] -= zw * cs  # t_n also scales every term through exp(-zeta w t_n)
    return cs, grad


def _gap_grad(d_t: np.ndarray) -> np.ndarray:
    """Chain rule from times to gaps: gap j shifts every t_i with i > j."""
    return np.cumsum(d_t[..., :0:-1], axis=-1)[..., ::-1]


def _times(g: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(g)])


def _vib(t: np.ndarray, m: Mode) -> float:
    return float(np.hypot(*_cs_grad(t, m)[0]))


class _AllModes:
    """(C, S) and their gap gradients for every constrained mode at once, cached for
    the last gaps: SLSQP asks for each constraint's value and Jacobian at the same
    point, and one vectorized pass over all modes beats one call per mode and kind."""

    def __init__(self, modes: list[Mode]) -> None:
        w = TWO_PI * np.array([m.freq_hz for m in modes])
        z = np.array([m.zeta for m in modes])
        self.zw = (z * w)[:, None]
        self.wd = (w * np.sqrt(1 - z**2))[:, None]
        self._key: bytes | None = None

    def at(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(C, S) per mode, and d(C, S)/d(gaps) per mode (modes x gaps)."""
        key = g.tobytes()
        if key != self._key:
            t = _times(g)
            a = (-1.0) ** np.arange(t.size)
            e = a * np.exp(self.zw * (t - t[-1]))
            co, si = e * np.cos(self.wd * t), e * np.sin(self.wd * t)
            c, s = co.sum(axis=1), si.sum(axis=1)
            dc = self.zw * co - self.wd * si
            ds = self.zw * si + self.wd * co
            dc[:, -1] -= self.zw[:, 0] * c  # t_n scales every term through exp(-zeta w t_n)
            ds[:, -1] -= self.zw[:, 0] * s
            self._val = (c, s, _gap_grad(dc), _gap_grad(ds))
            self._key = key
        return self._val


def _solve(
    n: int, gaps0: np.ndarray, suppress: list[Mode], amp: Mode, va: float, gap_max: float
) -> np.ndarray:
    ev = _AllModes([*suppress, amp])
    zero = np.array([m.bound == 0 for m in suppress] + [False])
    bounded = np.array([m.bound != 0 for m in suppress] + [False])
    b2 = np.array([(m.bound or 0.0) ** 2 for m in suppress] + [0.0])[bounded]
    cons = []
    if zero.any():  # zero vibration: C = S = 0 exactly
        cons.append(
            {
                "type": "eq",
                "fun": lambda g: np.concatenate([ev.at(g)[0][zero], ev.at(g)[1][zero]]),
                "jac": lambda g: np.vstack([ev.at(g)[2][zero], ev.at(g)[3][zero]]),
            }
        )

    def v2_jac(g: np.ndarray, sel: np.ndarray) -> np.ndarray:
        c, s, dc, ds = ev.at(g)
        return 2 * (c[sel, None] * dc[sel] + s[sel, None] * ds[sel])

    if bounded.any():  # V_j^2 <= bound^2
        cons.append(
            {
                "type": "ineq",
                "fun": lambda g: b2 - ev.at(g)[0][bounded] ** 2 - ev.at(g)[1][bounded] ** 2,
                "jac": lambda g: -v2_jac(g, bounded),
            }
        )
    last = np.zeros(zero.size, bool)
    last[-1] = True
    cons.append(  # V_a^2 >= va^2
        {
            "type": "ineq",
            "fun": lambda g: ev.at(g)[0][last] ** 2 + ev.at(g)[1][last] ** 2 - va**2,
            "jac": lambda g: v2_jac(g, last),
        }
    )
    res = minimize(
        lambda g: float(np.sum(g)),
        gaps0,
        jac=lambda g: np.ones_like(g),
        bounds=[(MIN_GAP_S, gap_max)] * (n - 1),
        constraints=cons,
        method="SLSQP",
        options={"maxiter": 80, "ftol": 1e-12},
    )
    return _times(res.x)


def _meets(t: np.ndarray, suppress: list[Mode], amp: Mode, va: float) -> bool:
    if np.any(np.diff(t) < MIN_GAP_S * 0.999):
        return False
    if any(_vib(t, m) > (m.bound or 0.0) + FEAS_TOL for m in suppress):
        return False
    return _vib(t, amp) >= va - FEAS_TOL


def sma_design(
    suppress: list[Mode],
    amplify: Mode,
    k_a: float = 1.0,
    max_impulses: int | None = None,
    random_starts: int = 6,
) -> SmaResult:
    """Shortest unity-magnitude shaper meeting every bound (see module doc).

    amplify.bound is V_a; when None it is V_a0, the initial guess's V at the mode.
    The target is k_a times that. Raises ValueError when nothing meets it.
    """
    if not suppress:
        raise ValueError("SMA needs at least one mode to suppress")
    if not np.isfinite(k_a) or k_a <= 0:
        raise ValueError(f"k_a must be positive, got {k_a!r}")
    suppress = [Mode(m.freq_hz, m.zeta, 0.0 if m.bound is None else m.bound) for m in suppress]
    guess = sma_initial_guess(suppress, amplify)
    va0 = float(residual_vibration(guess, amplify.freq_hz, amplify.zeta))
    va = k_a * (va0 if amplify.bound is None else amplify.bound)
    n_min = 2 * len(suppress) + 1  # each zero-vibration mode costs two equations
    # n unit impulses in phase give at most V = n: start where V_a is reachable
    n_min = max(n_min, int(np.ceil(va)) | 1)
    if max_impulses is None:
        max_impulses = n_min + 4
    if n_min > max_impulses:
        raise ValueError(f"V_a = {va:.3g} is beyond what {max_impulses} unit impulses can reach")
    d0 = guess.duration
    rng = np.random.default_rng(12345)  # fixed seed: same inputs, same design
    best: np.ndarray | None = None
    for n in range(n_min, max_impulses + 1, 2):
        starts = [np.full(n - 1, f * d0 / (n - 1)) for f in (0.3, 0.45, 0.6, 0.8, 1.0)]
        starts += [rng.uniform(0.2, 1.2, n - 1) * d0 / (n - 1) for _ in range(random_starts)]
        for g0 in starts:
            t = _solve(n, g0, suppress, amplify, va, d0)
            # more impulses must buy at least 1 % of duration to be worth their complexity
            if _meets(t, suppress, amplify, va) and (best is None or t[-1] < 0.99 * best[-1]):
                best = t
    if best is None:
        raise ValueError(
            f"SMA infeasible: no unity-magnitude shaper of up to {max_impulses} impulses "
            f"amplifies {amplify.freq_hz:g} Hz to V >= {va:.3f} while meeting the "
            f"suppressed-mode bounds; lower V_a (V_a0 of the initial guess is {va0:.3f}) "
            "or relax V_j"
        )
    amps = (-1.0) ** np.arange(best.size)
    return SmaResult(ImpulseSequence(best, amps), guess, va0, va)


def sma_shaper(suppress: list[Mode], amplify: Mode, k_a: float = 1.0) -> ImpulseSequence:
    """The SMA shaper alone (see sma_design)."""
    return sma_design(suppress, amplify, k_a).shaper
