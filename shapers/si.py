"""Specified-Insensitivity shapers: V <= V_tol over one or several frequency ranges.

Frequency sampling (Singhose, Seering & Singer 1996), in two stages:
1. A linear program on a coarse time grid: amplitudes >= 0 whose sampled (C, S)
   lie inside a polygon inscribed in the V_tol circle; bisection on the grid
   length gives a near-shortest feasible design and its impulse pattern.
2. SLSQP polish of that pattern with free impulse times and amplitudes,
   minimizing t_n under V(f_k)^2 <= V_tol^2 at finer samples.
The result is always re-checked on a dense grid; if the polish fails that check
the LP design (which passed it) is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lp_cuts import solve_simplex_lp
from .sequence import ImpulseSequence
from .solvers import minimize
from .vibration import TWO_PI, residual_vibration

MIN_FREQUENCY_HZ = 1e-3  # a 1000 s period: far below any crane mode, far above underflow
GRID_POINTS = 60
POLYGON_SIDES = 16
DENSE_POINTS = 2000
EXCHANGES = 4  # rounds of adding the dense grid's violations to the polish's samples
BISECT_TOL = 0.01  # the LP stage's duration, relative: the polish then finds the optimum


@dataclass(frozen=True)
class FrequencyRange:
    """Keep V <= v_tol for natural frequencies in [f_low, f_high] Hz at damping zeta."""

    f_low: float
    f_high: float
    zeta: float = 0.0
    v_tol: float = 0.05

    def __post_init__(self) -> None:
        if not (np.isfinite(self.f_low) and np.isfinite(self.f_high)):
            raise ValueError("range frequencies must be finite")
        if not MIN_FREQUENCY_HZ <= self.f_low <= self.f_high:
            raise ValueError(
                f"a range needs {MIN_FREQUENCY_HZ:g} <= f_low <= f_high, "
                f"got {self.f_low:g}:{self.f_high:g} Hz"
            )
        if not 0 <= self.zeta < 1:
            raise ValueError(f"range damping must satisfy 0 <= zeta < 1, got {self.zeta!r}")
        if not 0 < self.v_tol < 1:
            raise ValueError(f"v_tol must be in (0, 1), got {self.v_tol!r}")


MAX_POLISH_IMPULSES = 24
MAX_SAMPLES = 250  # per range; fewer samples only relax the LP, so infeasible stays proven


def frequency_samples(ranges: list[FrequencyRange], duration: float, density: float) -> np.ndarray:
    """Rows (f, zeta, v_tol): spacing keeps the phase step 2 pi df T near 0.15/density."""
    rows = []
    for r in ranges:
        step = 0.15 / (TWO_PI * max(duration, 1e-3) * density)
        n = min(int(MAX_SAMPLES * density), max(5, int(np.ceil((r.f_high - r.f_low) / step)) + 1))
        rows.extend((f, r.zeta, r.v_tol) for f in np.linspace(r.f_low, r.f_high, n))
    return np.array(rows)


def _cs_matrix(t: np.ndarray, samples: np.ndarray, t_end: float):
    f, z = samples[:, 0:1], samples[:, 1:2]
    w = TWO_PI * f
    e = np.exp(z * w * (t - t_end))
    ph = w * np.sqrt(1 - z**2) * t
    return e * np.cos(ph), e * np.sin(ph), z * w, w * np.sqrt(1 - z**2)


def sampling_lp(duration: float, samples: np.ndarray) -> tuple[np.ndarray, ...]:
    """The frequency-sampling LP at one grid length: (cost, rows, rhs, lower, upper) of
    argmin cost.x subject to rows x <= rhs, sum(x) = 1 and lower <= x <= upper, for the
    amplitudes x on the coarse grid over [0, duration].

    The cost is the amplitude-weighted mean time: a generic cost makes the LP's answer
    one vertex (the seed the polish starts from), whatever path the solver takes, and
    keeps its dual simplex from stalling (shapers/lp_cuts.py)."""
    t = np.linspace(0.0, duration, GRID_POINTS)
    c, s, _, _ = _cs_matrix(t, samples, duration)
    ang = TWO_PI * np.arange(POLYGON_SIDES) / POLYGON_SIDES
    rows = np.concatenate([np.cos(a) * c + np.sin(a) * s for a in ang])
    rhs = np.tile(samples[:, 2] * np.cos(np.pi / POLYGON_SIDES), POLYGON_SIDES)
    lower = np.zeros(GRID_POINTS)
    lower[-1] = 1e-4  # the last impulse sets t_n
    return t / duration, rows, rhs, lower, np.ones(GRID_POINTS)


def _lp(duration: float, samples: np.ndarray) -> np.ndarray | None:
    """Amplitudes on the coarse grid over [0, duration] meeting every sample, or None."""
    cost, rows, rhs, lower, upper = sampling_lp(duration, samples)
    return solve_simplex_lp(cost, rows, rhs, POLYGON_SIDES, lower, upper)


def _grid_sequence(duration: float, amps: np.ndarray) -> ImpulseSequence:
    t = np.linspace(0.0, duration, GRID_POINTS)
    keep = amps > 1e-9
    keep[0] = True
    return ImpulseSequence.from_unsorted(t[keep], np.where(keep, amps, 0)[keep] / amps.sum())


def _polish(seed: ImpulseSequence, samples: np.ndarray) -> ImpulseSequence | None:
    k = seed.n
    if k < 2 or k > MAX_POLISH_IMPULSES:
        return None  # too big to polish in interactive time; the LP design stands
    vt2 = samples[:, 2] ** 2

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return x[:k], np.concatenate([[0.0], np.cumsum(x[k:])])

    def cons(x: np.ndarray) -> np.ndarray:
        a, t = unpack(x)
        c, s, _, _ = _cs_matrix(t, samples, t[-1])
        return vt2 - (c @ a) ** 2 - (s @ a) ** 2

    def cons_jac(x: np.ndarray) -> np.ndarray:
        a, t = unpack(x)
        c, s, zw, wd = _cs_matrix(t, samples, t[-1])
        cv, sv = c @ a, s @ a
        d_a = -2 * (cv[:, None] * c + sv[:, None] * s)
        # d/dt_i of C and S (impulse i's own phase and decay), then t_n's global decay
        dc_t = a * (zw * c - wd * s)
        ds_t = a * (zw * s + wd * c)
        d_t = -2 * (cv[:, None] * dc_t + sv[:, None] * ds_t)
        d_t[:, -1] += 2 * (cv**2 + sv**2) * zw[:, 0]
        d_g = np.cumsum(d_t[:, :0:-1], axis=1)[:, ::-1]  # gap j moves every t_i, i > j
        return np.hstack([d_a, d_g])

    x0 = np.concatenate([seed.amplitudes, np.diff(seed.times)])
    obj_grad = np.concatenate([np.zeros(k), np.ones(k - 1)])
    sum_grad = 1.0 - obj_grad
    res = minimize(
        lambda x: float(np.sum(x[k:])),
        x0,
        jac=lambda x: obj_grad,
        bounds=[(0.0, 1.0)] * k + [(1e-4, None)] * (k - 1),
        constraints=[
            {"type": "ineq", "fun": cons, "jac": cons_jac},
            {"type": "eq", "fun": lambda x: np.sum(x[:k]) - 1.0, "jac": lambda x: sum_grad},
        ],
        method="SLSQP",
        options={"maxiter": 100, "ftol": 1e-12},
    )
    a, t = unpack(res.x)
    keep = a > 1e-6 * a.max()  # the LP pattern can leave vanishing impulses behind
    keep[0] = True
    try:
        return ImpulseSequence.from_unsorted(t[keep], a[keep] / a[keep].sum())
    except ValueError:
        return None


def _merge_close(seq: ImpulseSequence, gap: float) -> ImpulseSequence:
    """Fuse impulses closer than gap into one at their amplitude-weighted time."""
    groups: list[list[int]] = [[0]]
    for i in range(1, seq.n):
        if seq.times[i] - seq.times[groups[-1][-1]] < gap:
            groups[-1].append(i)
        else:
            groups.append([i])
    t, a = [], []
    for g in groups:
        w = seq.amplitudes[g]
        a.append(w.sum())
        t.append(float(np.dot(w, seq.times[g]) / w.sum()) if g[0] else 0.0)
    return ImpulseSequence.from_unsorted(t, a)


def _tidy(seq: ImpulseSequence, ranges: list, samples: np.ndarray) -> ImpulseSequence:
    """Polishing can park two impulses a hair apart; fuse them and polish again."""
    for _ in range(3):
        gaps = np.diff(seq.times)
        if gaps.size == 0 or gaps.min() > 0.01 * seq.duration:
            return seq
        again = _polish(_merge_close(seq, 0.01 * seq.duration), samples)
        if (
            again is None
            or again.duration > seq.duration * 1.001
            or max_violation(again, ranges) > 1e-9
        ):
            return seq
        seq = again
    return seq


def _worst_points(seq: ImpulseSequence, ranges: list[FrequencyRange]) -> np.ndarray:
    """Rows (f, zeta, v_tol) where V exceeds v_tol on the dense grid: each range's local
    maxima over it, to be held a hair under v_tol (empty: the design meets every range)."""
    rows = []
    for r in ranges:
        f = np.linspace(r.f_low, r.f_high, DENSE_POINTS)
        over = residual_vibration(seq, f, r.zeta) - r.v_tol
        peak = (over > 1e-9) & (over >= np.roll(over, 1)) & (over >= np.roll(over, -1))
        rows.extend((x, r.zeta, r.v_tol * (1 - 1e-6)) for x in f[peak])
    return np.array(rows).reshape(-1, 3)


def max_violation(seq: ImpulseSequence, ranges: list[FrequencyRange]) -> float:
    """Largest V - v_tol over a dense grid of every range (<= 0 means met)."""
    worst = -np.inf
    for r in ranges:
        f = np.linspace(r.f_low, r.f_high, DENSE_POINTS)
        worst = max(worst, float(np.max(residual_vibration(seq, f, r.zeta) - r.v_tol)))
    return worst


def si_shaper(
    ranges: list[FrequencyRange] | FrequencyRange,
    max_periods: float = 12.0,
) -> ImpulseSequence:
    """Shortest positive shaper found with V <= v_tol over every range (times s).

    Raises ValueError when no design of up to max_periods of the lowest frequency
    meets the ranges.
    """
    ranges = [ranges] if isinstance(ranges, FrequencyRange) else list(ranges)
    if not ranges:
        raise ValueError("SI needs at least one frequency range")
    f_min = min(r.f_low for r in ranges)
    t_cap = max_periods / f_min
    hi, sol = 0.5 / f_min, None
    while hi <= t_cap:
        sol = _lp(hi, frequency_samples(ranges, hi, 1.0))
        if sol is not None:
            break
        hi *= 1.4
    if sol is None:
        raise ValueError(
            f"SI infeasible: no positive shaper up to {t_cap:.2f} s "
            f"({max_periods:g} periods of {f_min:g} Hz) meets every range"
        )
    lo = hi / 1.4 if hi > 0.5 / f_min else 0.0
    while hi - lo > BISECT_TOL * hi:
        mid = 0.5 * (lo + hi)
        s_mid = _lp(mid, frequency_samples(ranges, mid, 1.0))
        if s_mid is None:
            lo = mid
        else:
            hi, sol = mid, s_mid
    coarse = _grid_sequence(hi, sol)
    # neighbouring grid impulses stand for one off-grid impulse: fuse them first
    seeds = [_merge_close(coarse, 1.5 * hi / (GRID_POINTS - 1)), coarse]
    for margin in (0.0, 0.005, 0.02):
        samples = frequency_samples(ranges, hi, 2.0)
        samples[:, 2] *= 1 - margin
        for seed in seeds:
            fine = _polish(seed, samples)
            for _ in range(EXCHANGES):
                if fine is None or fine.duration > coarse.duration:
                    break
                worst = _worst_points(fine, ranges)
                if worst.size == 0:
                    return _tidy(fine, ranges, samples)
                # V crept over V_tol between the samples: those frequencies join them, and
                # the polish goes on from where it stopped (a few iterations, not a restart)
                samples = np.vstack([samples, worst])
                fine = _polish(fine, samples)
    if max_violation(coarse, ranges) <= 1e-9:
        return coarse
    raise ValueError(
        f"SI infeasible in practice: the best grid design ({coarse.duration:.2f} s, "
        f"{coarse.n} impulses) still exceeds V_tol between samples; relax V_tol or narrow "
        "the ranges"
    )
