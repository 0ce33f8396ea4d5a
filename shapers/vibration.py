"""Percent residual vibration of an impulse sequence, and its sensitivity curve."""

from __future__ import annotations

import numpy as np

from .sequence import ImpulseSequence

TWO_PI = 2.0 * np.pi
REFINE = 255  # points per round when an insensitivity edge is refined


def check_mode(freq_hz: float, zeta: float) -> None:
    """Raise ValueError unless freq_hz > 0 and 0 <= zeta < 1."""
    if not np.isfinite(freq_hz) or freq_hz <= 0:
        raise ValueError(f"frequency must be a positive number of Hz, got {freq_hz!r}")
    if not np.isfinite(zeta) or zeta < 0 or zeta >= 1:
        raise ValueError(f"damping ratio zeta must satisfy 0 <= zeta < 1, got {zeta!r}")


def residual_vibration(seq: ImpulseSequence, freq_hz: object, zeta: object = 0.0) -> np.ndarray:
    """V(f, zeta): residual vibration relative to one unit impulse (1.0 = 100 %).

    freq_hz and zeta broadcast against each other; frequencies in Hz, natural
    (undamped) frequency of the mode.
    """
    f = np.asarray(freq_hz, dtype=float)
    z = np.asarray(zeta, dtype=float)
    if np.any(f < 0) or not np.all(np.isfinite(f)):
        raise ValueError("frequencies must be finite and non-negative")
    if np.any((z < 0) | (z >= 1)) or not np.all(np.isfinite(z)):
        raise ValueError("damping ratio zeta must satisfy 0 <= zeta < 1")
    if f.ndim == 1 and z.ndim == 0 and f.size >= 64:
        step = np.diff(f)
        if np.allclose(step, step[0], rtol=1e-12, atol=0):
            return _uniform_grid(seq, f[0], step[0], f.size, float(z))
    f, z = np.broadcast_arrays(f, z)
    w = TWO_PI * f[..., None]
    zw = z[..., None] * w
    wd = w * np.sqrt(1.0 - z[..., None] ** 2)
    t = seq.times
    # exp(zeta w (t_i - t_n)) folds the leading exp(-zeta w t_n) in without overflow
    e = seq.amplitudes * np.exp(zw * (t - t[-1]))
    ph = wd * t
    c = np.sum(e * np.cos(ph), axis=-1)
    s = np.sum(e * np.sin(ph), axis=-1)
    return np.hypot(c, s)


def _uniform_grid(seq: ImpulseSequence, f0: float, df: float, n: int, zeta: float) -> np.ndarray:
    """V on f0 + k df, k < n: phasors by angle addition, e^{i w_k t} = e^{i w_B t} e^{i w_r t}.

    float64 cos/sin cost ~35 ns each in numpy; this needs ~2 sqrt(n) of them per
    impulse instead of n, and two roundings per value (no long recurrences).
    """
    t = seq.times
    wd_scale = np.sqrt(1.0 - zeta**2)
    block = max(1, int(np.sqrt(n)))
    n_blocks = -(-n // block)
    # complex exponent per unit angular frequency: decay (t - t_n) zeta + i t sqrt(1 - zeta^2)
    expo = zeta * (t - t[-1]) + 1j * wd_scale * t
    w_base = TWO_PI * (f0 + df * block * np.arange(n_blocks))
    w_off = TWO_PI * df * np.arange(block)
    base = np.exp(np.multiply.outer(w_base, expo)) * seq.amplitudes
    off = np.exp(np.multiply.outer(w_off, expo))
    total = np.einsum("bj,rj->br", base, off).ravel()[:n]
    return np.abs(total)


def sensitivity_curve(
    seq: ImpulseSequence, f_min: float, f_max: float, n: int = 2000, zeta: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies Hz, V) on n evenly spaced points in [f_min, f_max]."""
    if not (0 <= f_min < f_max):
        raise ValueError("need 0 <= f_min < f_max")
    f = np.linspace(f_min, f_max, int(n))
    return f, residual_vibration(seq, f, zeta)


def insensitivity(
    seq: ImpulseSequence,
    freq_hz: float,
    zeta: float = 0.0,
    v_tol: float = 0.05,
    resolution: int = 4000,
) -> tuple[float, float, float]:
    """(f_low, f_high, width/f) of the contiguous V <= v_tol band around freq_hz.

    Returns (nan, nan, 0.0) when V(freq_hz) itself exceeds v_tol. The edges are
    located on a grid of `resolution` points over (0, 3 f] and refined, a cell at a
    time, on REFINE points at once (each round narrows the bracket REFINE + 1 times:
    8 vectorized rounds reach the last bit where bisection took 60 scalar calls).
    """
    check_mode(freq_hz, zeta)
    slack = 1e-9  # a design that touches v_tol exactly (EI) still counts as inside
    if residual_vibration(seq, freq_hz, zeta) > v_tol + slack:
        return float("nan"), float("nan"), 0.0

    def edge(direction: int) -> float:
        grid = (
            np.linspace(freq_hz, 3.0 * freq_hz, resolution)
            if direction > 0
            else np.linspace(freq_hz, 1e-6 * freq_hz, resolution)
        )
        v = residual_vibration(seq, grid, zeta)
        idx = np.nonzero(v > v_tol + slack)[0]
        if idx.size == 0:
            return float(grid[-1])
        inside, out = float(grid[idx[0] - 1]), float(grid[idx[0]])  # V ok at one, over at other
        for _ in range(12):  # (REFINE + 1)^12 far past 2^53: the loop ends on its test
            pts = inside + (out - inside) * np.arange(1, REFINE + 1) / (REFINE + 1)
            over = np.nonzero(residual_vibration(seq, pts, zeta) > v_tol + slack)[0]
            k = int(over[0]) if over.size else REFINE  # the first point past the edge
            new_in = float(pts[k - 1]) if k > 0 else inside
            new_out = float(pts[k]) if k < REFINE else out
            if (new_in, new_out) == (inside, out):
                break  # no float lies between them
            inside, out = new_in, new_out
        return inside

    f_lo, f_hi = edge(-1), edge(+1)
    return f_lo, f_hi, (f_hi - f_lo) / freq_hz
