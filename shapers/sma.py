"""Selective Mode Amplification shapers (Miller 2015, ch. 2).

Unity-magnitude impulses A_i = (-1)^(i+1) (odd count, so they sum to 1) that
suppress some modes (V_j <= bound, often 0) and amplify one (V_a >= bound), of
minimum duration. Seeded by the convolution of UM-ZV shapers for the suppressed
modes with a UM-MV shaper for the amplified mode, then solved with SLSQP over the
impulse gaps for fewer impulses and a shorter duration.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .bounds import SMA_MAX_IMPULSES
from .closed_form import convolve_all, ummv_shaper, umzv_shaper
from .sequence import ImpulseSequence
from .solvers import fsolve, minimize
from .target import TargetMode
from .vibration import TWO_PI, residual_vibration

# No two impulses closer than this: a drive cannot resolve a +1/-1 pair 1 ms apart,
# and such a pair only cancels itself (issue 17).
MIN_GAP_S = 0.01
FEAS_TOL = 1e-6
MAX_IMPULSES = SMA_MAX_IMPULSES
IDLE_COUNTS = 2  # ... unless this many counts in a row shorten nothing


@dataclass(frozen=True)
class SmaResult:
    shaper: ImpulseSequence
    initial_guess: ImpulseSequence
    va_initial: float  # V_a0: V of the initial guess at the amplified mode
    va_target: float
    counts: tuple[int, ...] = ()  # the counts the shortest-design search ran, fewest first


def sma_initial_guess(suppress: list[TargetMode], amplify: TargetMode) -> ImpulseSequence:
    """UM-ZV for each suppressed mode convolved with UM-MV for the amplified one."""
    parts = [umzv_shaper(m.frequency_hz, m.damping_ratio) for m in suppress]
    parts.append(ummv_shaper(amplify.frequency_hz, amplify.damping_ratio))
    return convolve_all(parts)


def _cs_grad(t: np.ndarray, m: TargetMode) -> tuple[np.ndarray, np.ndarray]:
    """(C, S) scaled by exp(-zeta w t_n), and their 2 x n gradient in the times."""
    w = TWO_PI * m.frequency_hz
    zw, wd = m.damping_ratio * w, w * np.sqrt(1 - m.damping_ratio**2)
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


def _vib(t: np.ndarray, m: TargetMode) -> float:
    return float(np.hypot(*_cs_grad(t, m)[0]))


class _AllModes:
    """(C, S) and their gap gradients for every constrained mode at once, cached for
    the last gaps: SLSQP asks for each constraint's value and Jacobian at the same
    point, and one vectorized pass over all modes beats one call per mode and kind.
    The gradients are built only when a Jacobian is asked for: SLSQP's line search
    visits about three points for each one where it takes gradients."""

    def __init__(self, modes: list[TargetMode]) -> None:
        w = TWO_PI * np.array([m.frequency_hz for m in modes])
        z = np.array([m.damping_ratio for m in modes])
        self.zw = (z * w)[:, None]
        self.wd = (w * np.sqrt(1 - z**2))[:, None]
        self._undamped = not np.any(self.zw)
        self._key: bytes | None = None
        self._grad_key: bytes | None = None
        self._signs = np.zeros(0)  # +1, -1, ... for the impulse count last seen

    def values(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(C, S) per mode."""
        key = g.tobytes()
        if key != self._key:
            t = _times(g)
            if self._signs.size != t.size:
                self._signs = (-1.0) ** np.arange(t.size)
            # undamped, exp(0) = 1 exactly: the signs alone, one array op instead of four
            e = self._signs if self._undamped else self._signs * np.exp(self.zw * (t - t[-1]))
            phase = self.wd * t
            self._co, self._si = e * np.cos(phase), e * np.sin(phase)
            self._cs = (self._co.sum(axis=1), self._si.sum(axis=1))
            self._key = key
        return self._cs

    def at(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(C, S) per mode, and d(C, S)/d(gaps) per mode (modes x gaps)."""
        c, s = self.values(g)
        if self._grad_key != self._key:
            co, si = self._co, self._si
            dc = self.zw * co - self.wd * si
            ds = self.zw * si + self.wd * co
            dc[:, -1] -= self.zw[:, 0] * c  # t_n scales every term through exp(-zeta w t_n)
            ds[:, -1] -= self.zw[:, 0] * s
            self._grads = (_gap_grad(dc), _gap_grad(ds))
            self._grad_key = self._key
        return c, s, *self._grads


def _constraints(suppress: list[TargetMode], amp: TargetMode, va: float | None):
    """SLSQP constraints on the gaps: suppressed bounds, and V_a^2 >= va^2 unless None."""
    ev = _AllModes([*suppress, amp])
    zero = np.array([m.bound == 0 for m in suppress] + [False])
    bounded = np.array([m.bound != 0 for m in suppress] + [False])
    b2 = np.array([(m.bound or 0.0) ** 2 for m in suppress] + [0.0])[bounded]
    last = np.zeros(zero.size, bool)
    last[-1] = True

    def v2(g: np.ndarray, sel: np.ndarray) -> np.ndarray:
        c, s = ev.values(g)
        return c[sel] ** 2 + s[sel] ** 2

    def v2_jac(g: np.ndarray, sel: np.ndarray) -> np.ndarray:
        c, s, dc, ds = ev.at(g)
        return 2 * (c[sel, None] * dc[sel] + s[sel, None] * ds[sel])

    def cs0(g: np.ndarray) -> np.ndarray:  # (C, S) of the zero-vibration modes: one read
        c, s = ev.values(g)
        return np.concatenate([c[zero], s[zero]])

    def cs0_jac(g: np.ndarray) -> np.ndarray:
        _, _, dc, ds = ev.at(g)
        return np.vstack([dc[zero], ds[zero]])

    cons = []
    if zero.any():  # zero vibration: C = S = 0 exactly
        cons.append({"type": "eq", "fun": cs0, "jac": cs0_jac})
    if bounded.any():  # V_j^2 <= bound^2
        cons.append(
            {
                "type": "ineq",
                "fun": lambda g: b2 - v2(g, bounded),
                "jac": lambda g: -v2_jac(g, bounded),
            }
        )
    if va is not None:  # V_a^2 >= va^2
        cons.append(
            {
                "type": "ineq",
                "fun": lambda g: v2(g, last) - va**2,
                "jac": lambda g: v2_jac(g, last),
            }
        )
    return cons, (lambda g: float(v2(g, last)[0])), (lambda g: v2_jac(g, last)[0])


def _solve(
    gaps0: np.ndarray, suppress: list[TargetMode], amp: TargetMode, va: float, gap_max: float
) -> np.ndarray:
    """Shortest times from one start: minimize t_n under every bound."""
    cons, _, _ = _constraints(suppress, amp, va)
    eq = next((c for c in cons if c["type"] == "eq"), None)
    if eq is not None and eq["fun"](gaps0).size == gaps0.size:
        # as many zero-vibration equations as gaps: the feasible set is isolated points,
        # so the root this start leads to is all there is to find (SLSQP took up to 80
        # iterations to wander to it); a root that misses a bound fails _meets
        g = fsolve(eq["fun"], gaps0, fprime=eq["jac"], xtol=1e-13, full_output=True)[0]
        return _times(g)
    res = minimize(
        lambda g: float(np.sum(g)),
        gaps0,
        jac=lambda g: np.ones_like(g),
        bounds=[(MIN_GAP_S, max(gap_max, 2 * float(gaps0.max())))] * gaps0.size,
        constraints=cons,
        method="SLSQP",
        options={"maxiter": 80, "ftol": 1e-12},
    )
    return _times(res.x)


def _strongest(
    gaps0: np.ndarray, suppress: list[TargetMode], amp: TargetMode, gap_max: float
) -> np.ndarray:
    """Times from one start that maximize V_a under the suppressed bounds."""
    cons, va2, va2_jac = _constraints(suppress, amp, None)
    res = minimize(
        lambda g: -va2(g),
        gaps0,
        jac=lambda g: -va2_jac(g),
        bounds=[(MIN_GAP_S, max(gap_max, 2 * float(gaps0.max())))] * gaps0.size,
        constraints=cons,
        method="SLSQP",
        options={"maxiter": 200, "ftol": 1e-12},
    )
    return _times(res.x)


def _meets(t: np.ndarray, suppress: list[TargetMode], amp: TargetMode, va: float) -> bool:
    if np.any(np.diff(t) < MIN_GAP_S * (1 - 1e-9)):
        return False
    if any(_vib(t, m) > (m.bound or 0.0) + FEAS_TOL for m in suppress):
        return False
    return _vib(t, amp) >= va - FEAS_TOL


def _meets_suppressed(t: np.ndarray, suppress: list[TargetMode]) -> bool:
    return bool(np.all(np.diff(t) >= MIN_GAP_S * (1 - 1e-9))) and all(
        _vib(t, m) <= (m.bound or 0.0) + FEAS_TOL for m in suppress
    )


def _pruned(
    t: np.ndarray, suppress: list[TargetMode], amp: TargetMode, va: float, gap_max: float
) -> np.ndarray:
    """Drop +1/-1 pairs squeezed to the minimum gap (they nearly cancel: a dipole that
    only pads the count) while the rest, re-solved, still meets every bound."""
    while t.size > 3:
        gaps = np.diff(t)
        i = int(np.argmin(gaps))
        if gaps[i] > MIN_GAP_S * 1.01:
            return t
        rest = np.delete(t, [i, i + 1]) if i > 0 else np.delete(t, [1, 2])
        g = np.maximum(np.diff(rest - rest[0]), MIN_GAP_S)
        again = _solve(g, suppress, amp, va, gap_max)
        if not _meets(again, suppress, amp, va):
            return t
        t = again
    return t


def _choose(found: list[np.ndarray]) -> np.ndarray | None:
    """Fewest impulses first; more only for 1 % less duration. A pair left at the
    minimum gap (a dipole a shorter count does without) counts only if nothing else does."""
    clean = [t for t in found if np.diff(t).min() > MIN_GAP_S * 1.01] or found
    best = None
    for t in sorted(clean, key=lambda t: (t.size, t[-1])):
        if best is None or t[-1] < 0.99 * best[-1]:
            best = t
    return best


def _starts(n: int, d0: float, random_starts: int, half_period: float) -> list[np.ndarray]:
    """Start gaps for n impulses; seeded by n alone, so every V_a sees the same starts.
    Besides even and random spreads: gaps of half the amplified mode's period, where
    alternating impulses add in phase there (V = n), with odd multiples mixed in."""
    rng = np.random.default_rng(12345 + n)
    starts = [np.full(n - 1, f * d0 / (n - 1)) for f in (0.3, 0.45, 0.6, 0.8, 1.0)]
    starts.append(np.full(n - 1, half_period))
    for _ in range(2):
        starts.append(half_period * rng.choice([1.0, 1.0, 3.0], n - 1))
    starts += [rng.uniform(0.2, 1.2, n - 1) * d0 / (n - 1) for _ in range(random_starts)]
    return [np.maximum(g, MIN_GAP_S) for g in starts]


def sma_design(
    suppress: list[TargetMode],
    amplify: TargetMode,
    k_a: float = 1.0,
    max_impulses: int = MAX_IMPULSES,
    random_starts: int = 6,
) -> SmaResult:
    """Shortest unity-magnitude shaper of at most max_impulses meeting every bound.

    amplify.bound is V_a; when None it is V_a0, the initial guess's V at the mode.
    The target is k_a times that. Every odd impulse count from the fewest the
    constraints allow up to max_impulses is searched, fewest first; more impulses
    are kept only if they shorten the shaper by 1 %. When no start reaches the
    target, the strongest amplification the bound allows is sought: a target under it
    is met by that design (so feasibility is monotone in V_a), one above it raises
    ValueError naming the largest V_a reachable.
    """
    if not suppress:
        raise ValueError("SMA needs at least one mode to suppress")
    if not np.isfinite(k_a) or k_a <= 0:
        raise ValueError(f"k_a must be positive, got {k_a!r}")
    if max_impulses < 3 or max_impulses > 41:
        raise ValueError(f"max_impulses must be within 3-41, got {max_impulses!r}")
    suppress = [replace(m, bound=0.0 if m.bound is None else m.bound) for m in suppress]
    guess = sma_initial_guess(suppress, amplify)
    va0 = float(residual_vibration(guess, amplify.frequency_hz, amplify.damping_ratio))
    va = k_a * (va0 if amplify.bound is None else amplify.bound)
    if va <= FEAS_TOL:
        raise ValueError(
            f"SMA infeasible: V_a = {va:.3g} at {amplify.frequency_hz:g} Hz is no amplification "
            "(the suppressed modes already cancel it); give V_a > 0"
        )
    for m in suppress:  # V <= V_j and V >= V_a at one mode: proven without a search
        same = np.isclose(m.frequency_hz, amplify.frequency_hz, rtol=1e-12, atol=0) and (
            m.damping_ratio == amplify.damping_ratio
        )
        if same and m.bound < va - FEAS_TOL:
            raise ValueError(
                f"SMA infeasible: {amplify.frequency_hz:g} Hz is both suppressed (V <= "
                f"{m.bound:.3g}) and amplified (V >= {va:.3g}); amplify another mode"
            )
    n_zero = sum(m.bound == 0 for m in suppress)
    # each zero-vibration mode costs two equations; n unit impulses reach at most V = n
    n_min = max(2 * n_zero + 1, int(np.ceil(va - FEAS_TOL)) | 1, 3)
    top = max_impulses if max_impulses % 2 else max_impulses - 1
    d0 = guess.duration
    half = 0.5 / (amplify.frequency_hz * np.sqrt(1 - amplify.damping_ratio**2))
    found: list[np.ndarray] = []
    best, idle = None, 0
    counts: list[int] = []
    for n in range(n_min, top + 1, 2):
        counts.append(n)
        for g0 in _starts(n, d0, random_starts, half):
            t = _solve(g0, suppress, amplify, va, d0)
            if _meets(t, suppress, amplify, va):
                found.append(_pruned(t, suppress, amplify, va, d0))
        now = _choose(found)
        # more impulses are kept only for 1 % less duration: after IDLE_COUNTS counts in
        # a row that gave none, larger counts are not searched. A count whose pruned
        # designs only tie the best (the same shaper, a few ulp shorter) gave none: on
        # exact comparison such a tie restarted the count, and one more count was searched
        shorter = best is None or now is None or now[-1] < 0.99 * best[-1]
        idle = 0 if shorter else idle + 1
        best = now
        if idle >= IDLE_COUNTS:
            break
    if best is None:
        reach, strongest = _strongest_design(suppress, amplify, d0, top, random_starts)
        if strongest is None or reach < va - FEAS_TOL:
            raise ValueError(
                f"SMA infeasible: no unity-magnitude shaper of up to {top} impulses "
                f"amplifies {amplify.frequency_hz:g} Hz to V >= {va:.3f} while meeting the "
                f"suppressed-mode bounds; the largest V_a reachable is {reach:.3f} "
                f"(V_a0 of the initial guess is {va0:.3f}); lower V_a or relax V_j"
            )
        best = strongest
        shorter = _solve(np.diff(best), suppress, amplify, va, d0)
        if _meets(shorter, suppress, amplify, va) and shorter[-1] < best[-1]:
            best = shorter
    amps = (-1.0) ** np.arange(best.size)
    return SmaResult(ImpulseSequence(best, amps), guess, va0, va, tuple(counts))


def _strongest_design(
    suppress: list[TargetMode], amplify: TargetMode, d0: float, top: int, random_starts: int
) -> tuple[float, np.ndarray | None]:
    """(largest V_a found, its times) over every odd count up to top."""
    n_zero = sum(m.bound == 0 for m in suppress)
    half = 0.5 / (amplify.frequency_hz * np.sqrt(1 - amplify.damping_ratio**2))
    reach, best = 0.0, None
    for n in range(max(2 * n_zero + 1, 3), top + 1, 2):
        for g0 in _starts(n, d0, random_starts, half):
            t = _strongest(g0, suppress, amplify, d0)
            v = _vib(t, amplify)
            if _meets_suppressed(t, suppress) and v > reach:
                reach, best = v, t
    return reach, best


def sma_shaper(
    suppress: list[TargetMode], amplify: TargetMode, k_a: float = 1.0
) -> ImpulseSequence:
    """The SMA shaper alone (see sma_design)."""
    return sma_design(suppress, amplify, k_a).shaper
