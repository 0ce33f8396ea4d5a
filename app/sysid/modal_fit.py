"""Modes of a free response measured on several channels, each one reported only when
the record shows it above its own noise.

Model, shared by the C channels (hook angles phi_1, phi_2, or any CSV columns):
    y_j(t) = c_j + sum_k e^{-r_k w_k t} (a_jk cos w_k t + b_jk sin w_k t) + noise_j
A crane mode moves every hook at one frequency and decay, so (w_k, r_k) are common and
only the amplitudes are per channel. They are linear and solved exactly for each trial
(w, r) (variable projection). The decay is held to a mode's: r = zeta / sqrt(1 - zeta^2)
within R_LO-R_HI. A free decay would fit a burst of noise at the record's start as a
heavily damped "mode", and the test below would undercount the fit's freedom.
Dropouts (exact zeros) are left out, per channel. Each channel is weighted by its
noise sd, estimated from the fit's residual, so a quiet hook counts for what it is worth.

Modes are added one at a time, at the highest peak of the residual's periodogram, and
all are refitted together. A mode is kept only when it passes a significance test.
D is the drop in the weighted residual sum of squares that the mode buys, in units of
the noise variance. Under noise alone, fitting a sinusoid with a free decay at one
frequency drops it by chi2 with 2C + 1 degrees of freedom. The search picks the best of
about M = 2 * band * T independent frequencies, so the p-value is Bonferroni's
M * P(chi2_{2C+1} > D) (Fisher's test for hidden periodicities, extended to damped
sinusoids on C channels). The first peak that fails the test is kept as a `candidate`:
an SMA-shaped run can amplify it and test it again at its own frequency, where no
search over the band is paid for (`confirm_at`).
Frequencies and damping ratios come with 1-sigma uncertainties from the Gauss-Newton
covariance of the final fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from app.sysid.lsq import LsqResult, bounded_lsq

ALPHA = 0.001  # a mode is reported when noise alone would make its peak 0.1 % of the time
AMPLITUDE_FLOOR = 0.01  # and it is at least 1 % of the largest (a noise-free record's
# residual is model error, not noise: it would pass any significance test)
CANDIDATE_P = 0.2  # a failed peak this likely to be real is worth a confirming run
F_LO, F_HI = 0.1, 3.0  # Hz: the band searched
N_MAX = 6
TWO_PI = 2 * np.pi
R_LO, R_HI = -0.01, 0.15  # decay per radian: zeta from -0.01 (slight growth) to 0.149


@dataclass(frozen=True)
class FittedMode:
    frequency_hz: float
    frequency_sd_hz: float
    damping_ratio: float
    damping_sd: float
    amplitudes: tuple[float, ...]  # per channel, at the record's first sample
    p_value: float  # of the test that let it in (or failed it, for a candidate)

    @property
    def amplitude(self) -> float:
        return max(self.amplitudes)


@dataclass
class ModalFit:
    modes: list[FittedMode] = field(default_factory=list)
    candidate: FittedMode | None = None  # the strongest peak that failed the test
    noise_sd: list[float] = field(default_factory=list)  # per channel, from the residual


@dataclass
class _Channels:
    """Valid samples of each channel, times from the record's first sample."""

    t: list[np.ndarray]
    y: list[np.ndarray]
    grid: np.ndarray  # the full uniform time grid (for the periodogram)
    idx: list[np.ndarray]  # positions of the valid samples on the grid

    @classmethod
    def of(cls, t: np.ndarray, Y: np.ndarray, masks: np.ndarray | None) -> _Channels:
        t = np.asarray(t, float)
        Y = np.asarray(Y, float).reshape(t.size, -1)
        M = (Y != 0.0) if masks is None else np.asarray(masks, bool).reshape(Y.shape)
        grid = t - t[0]
        idx = [np.nonzero(M[:, j])[0] for j in range(Y.shape[1])]
        return cls([grid[i] for i in idx], [Y[i, j] for j, i in enumerate(idx)], grid, idx)

    @property
    def n(self) -> int:
        return len(self.y)

    @cached_property
    def groups(self) -> list[list[int]]:
        """Channels grouped by their valid samples (a record without dropouts: one)."""
        out: dict[bytes, list[int]] = {}
        for j, i in enumerate(self.idx):
            out.setdefault(i.tobytes(), []).append(j)
        return list(out.values())

    @property
    def span(self) -> float:
        return float(self.grid[-1] - self.grid[0])


def basis(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """[1, e^{-rwt} cos wt, e^{-rwt} sin wt, ...] for theta = [w_1, r_1, w_2, r_2, ...]
    (w the damped frequency in rad/s, r the decay per radian)."""
    w, r = np.reshape(theta, (-1, 2)).T
    wt = np.multiply.outer(t, w)  # samples x modes, every mode in one pass
    e = np.exp(-r * wt)
    A = np.empty((t.size, 1 + 2 * w.size))
    A[:, 0] = 1.0
    A[:, 1::2] = e * np.cos(wt)
    A[:, 2::2] = e * np.sin(wt)
    return A


def _project(ch: _Channels, theta: np.ndarray, w: np.ndarray):
    """Per channel: (linear coefficients, residual) at theta; weighted residual stacked.
    Channels with the same valid samples share one basis and one solve."""
    coefs: list = [None] * ch.n
    res: list = [None] * ch.n
    for members in ch.groups:
        A = basis(ch.t[members[0]], theta)
        Y = np.column_stack([ch.y[j] for j in members])
        C, *_ = np.linalg.lstsq(A, Y, rcond=None)
        R = A @ C - Y
        for k, j in enumerate(members):
            coefs[j], res[j] = C[:, k], R[:, k]
    return coefs, res, np.concatenate([r * wj for r, wj in zip(res, w)])


def _bounds(k: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.tile([TWO_PI * 0.02, R_LO], k)
    hi = np.tile([TWO_PI * 10.0, R_HI], k)
    return lo, hi


def fit_theta(ch: _Channels, theta0: np.ndarray, w: np.ndarray, lo=None,
              hi=None) -> LsqResult:  # fmt: skip
    """Nonlinear least squares over (w, r) with the amplitudes projected out."""
    blo, bhi = _bounds(theta0.size // 2)
    lo = blo if lo is None else lo
    hi = bhi if hi is None else hi
    x0 = np.clip(theta0, lo + 1e-9, hi - 1e-9)
    return bounded_lsq(lambda th: _project(ch, th, w)[2], x0, lo, hi)


def refine(t: np.ndarray, Y: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """theta = [w_d, r, ...] refitted to a record with every sample valid."""
    Y = np.asarray(Y, float).reshape(len(t), -1)
    ch = _Channels.of(t, Y, np.ones(Y.shape, bool))
    return fit_theta(ch, np.asarray(theta0, float), np.ones(ch.n)).x


def theta_of(modes: list[tuple[float, float | None]]) -> np.ndarray:
    """theta = [w_d, r, ...] of modes given as (natural frequency Hz, damping ratio)."""
    out = []
    for f, z in modes:
        z = min(max(z or 0.0, -0.5), 0.5)
        q = np.sqrt(1 - z * z)
        out += [TWO_PI * f * q, z / q]
    return np.array(out, float)


def natural_hz(theta: np.ndarray) -> np.ndarray:
    """Natural frequencies (Hz) of theta = [w_d, r, ...]."""
    wd, r = np.reshape(theta, (-1, 2)).T
    return wd * np.sqrt(1 + r * r) / TWO_PI


def _rss(res: list[np.ndarray]) -> np.ndarray:
    return np.array([float(r @ r) for r in res])


def _sd(rss: np.ndarray, ch: _Channels, k: int) -> np.ndarray:
    """Per-channel noise sd with k modes fitted: each channel spends 1 + 2k linear
    parameters and a C-th share of the 2k common ones."""
    dof = np.array([yj.size for yj in ch.y]) - 1 - 2 * k - 2 * k / ch.n
    return np.sqrt(np.maximum(rss, 1e-300) / np.maximum(dof, 1.0))


def _peak(ch: _Channels, res: list[np.ndarray], w: np.ndarray, taken: list[float],
          f_lo: float, f_hi: float) -> float | None:  # fmt: skip
    """Frequency of the highest peak of the weighted residual periodogram (channels
    summed; dropouts as zeros), away from the modes already fitted."""
    n = ch.grid.size
    nfft = 8 * int(2 ** np.ceil(np.log2(n)))
    dt = float(np.median(np.diff(ch.grid)))
    f = np.fft.rfftfreq(nfft, dt)
    p = np.zeros(f.size)
    for r, i, wj in zip(res, ch.idx, w):
        full = np.zeros(n)
        full[i] = r * wj
        p += np.abs(np.fft.rfft(full, nfft)) ** 2
    ok = (f >= f_lo) & (f <= f_hi)
    for ft in taken:  # a fitted mode's own leftovers are not a new mode
        ok &= np.abs(f - ft) > 0.75 / max(ch.span, 1e-9)
    if not ok.any():
        return None
    k = int(np.argmax(np.where(ok, p, -1.0)))
    if 0 < k < f.size - 1:
        a, b, c = np.log(p[k - 1 : k + 2] + 1e-300)
        den = a - 2 * b + c
        return float(f[k] + (0.5 * (a - c) / den if den != 0 else 0.0) * (f[1] - f[0]))
    return float(f[k])


def _modes(ch: _Channels, theta: np.ndarray, coefs: list, cov: np.ndarray | None,
           p_values: list[float]) -> list[FittedMode]:  # fmt: skip
    out = []
    for k, (wd, r) in enumerate(np.reshape(theta, (-1, 2))):
        q = float(np.sqrt(1 + r * r))
        wn, zeta = float(wd * q), float(r / q)
        if cov is not None:
            # f_n = w_d sqrt(1 + r^2) / 2 pi, zeta = r / sqrt(1 + r^2): first order
            g_f = np.array([q, wd * r / q]) / TWO_PI
            g_z = np.array([0.0, 1 / q**3])
            blk = cov[2 * k : 2 * k + 2, 2 * k : 2 * k + 2]
            sd_f, sd_z = float(np.sqrt(g_f @ blk @ g_f)), float(np.sqrt(g_z @ blk @ g_z))
        else:
            sd_f = sd_z = float("nan")
        amps = tuple(float(np.hypot(c[1 + 2 * k], c[2 + 2 * k])) for c in coefs)
        out.append(FittedMode(wn / TWO_PI, sd_f, zeta, sd_z, amps, p_values[k]))
    return out


def _covariance(ch: _Channels, theta: np.ndarray, w: np.ndarray, lo=None, hi=None):
    """Gauss-Newton covariance of (w, r) after a polish at the final weights."""
    res = fit_theta(ch, theta, w, lo, hi)
    dof = max(sum(yj.size for yj in ch.y) - ch.n * (1 + theta.size) - theta.size, 1)
    s2 = float(res.fun @ res.fun) / dof  # ~1 when the weights are right
    try:
        return np.linalg.inv(res.jac.T @ res.jac) * s2
    except np.linalg.LinAlgError:
        return None


def chi2_sf_odd(k: int, x: float) -> float:
    """P(chi2_k > x) for odd k = 2m + 1, in closed form (Abramowitz and Stegun 26.4.4):
    erfc(sqrt(x/2)) + sqrt(2x/pi) e^{-x/2} sum_{j<m} x^j / (1 3 5 ... (2j+1)).
    The test's degrees of freedom are always odd (2C + 1), and scipy.special would cost
    the command scipy's import (tests/test_lsq.py checks it against scipy's chdtrc)."""
    if k < 1 or k % 2 == 0:
        raise ValueError(f"chi2_sf_odd: k must be odd and positive, got {k}")
    x = max(float(x), 0.0)
    term, total = 1.0, 0.0
    for j in range((k - 1) // 2):
        term = term * x / (2 * j + 1) if j else 1.0
        total += term
    return math.erfc(math.sqrt(x / 2)) + math.sqrt(2 * x / math.pi) * math.exp(-x / 2) * total


def p_value(drop: float, channels: int, searched: float) -> float:
    """Chance that noise alone buys this drop (in noise variances) somewhere among
    `searched` independent frequencies."""
    return float(min(1.0, max(searched, 1.0) * chi2_sf_odd(2 * channels + 1, drop)))


def fit_modes(
    t: np.ndarray,
    Y: np.ndarray,
    masks: np.ndarray | None = None,
    f_lo: float = F_LO,
    f_hi: float = F_HI,
    n_max: int = N_MAX,
    alpha: float = ALPHA,
    floor: float = 0.0,
) -> ModalFit:
    """The significant modes of a record Y (samples x channels) at times t; see the
    module doc. Exact zeros are dropouts unless `masks` says otherwise. No mode under
    `floor` (an amplitude, in the record's units) or under AMPLITUDE_FLOOR of the
    record's largest is reported: below that the residual is model error."""
    ch = _Channels.of(t, Y, masks)
    if min(yj.size for yj in ch.y) < 20 or ch.span <= 0:
        raise ValueError("record: fewer than 20 valid samples on a channel")
    searched = 2.0 * (f_hi - f_lo) * ch.span
    theta = np.zeros(0)
    coefs, res, _ = _project(ch, theta, np.ones(ch.n))
    rss = _rss(res)
    sd = _sd(rss, ch, 0)
    p_kept: list[float] = []
    candidate = None
    while len(p_kept) < n_max:
        taken = list(natural_hz(theta))
        f0 = _peak(ch, res, 1 / sd, taken, f_lo, f_hi)
        if f0 is None:
            break
        fit = fit_theta(ch, np.concatenate([theta, [TWO_PI * f0, 0.0]]), 1 / sd)
        c_new, r_new, _ = _project(ch, fit.x, 1 / sd)
        rss_new = _rss(r_new)
        sd_new = _sd(rss_new, ch, len(p_kept) + 1)
        drop = float(np.sum((rss - rss_new) / sd_new**2))
        p = p_value(drop, ch.n, searched)
        trial = _modes(ch, fit.x, c_new, None, [*p_kept, p])
        newest = trial[-1]
        top = max(AMPLITUDE_FLOOR * max(m.amplitude for m in trial), floor)
        freqs = sorted(m.frequency_hz for m in trial)
        distinct = all(b - a > 0.5 / ch.span for a, b in zip(freqs, freqs[1:]))
        in_band = f_lo <= newest.frequency_hz <= f_hi
        large = all(m.amplitude >= top for m in trial)
        if p < alpha and in_band and distinct and large:
            theta, coefs, res, rss, sd = fit.x, c_new, r_new, rss_new, sd_new
            p_kept.append(p)
            continue
        if alpha <= p < CANDIDATE_P and in_band and newest.amplitude >= top:
            candidate = newest  # too weak for the test, not for a confirming run
        break
    cov = _covariance(ch, theta, 1 / sd) if theta.size else None
    modes = _modes(ch, theta, coefs, cov, p_kept)
    order = np.argsort([m.frequency_hz for m in modes])
    return ModalFit([modes[i] for i in order], candidate, [float(s) for s in sd])


def confirm_at(
    t: np.ndarray,
    Y: np.ndarray,
    f_hz: float,
    window: float = 0.03,
    masks: np.ndarray | None = None,
    alpha: float = ALPHA,
    base: ModalFit | None = None,
    floor: float = 0.0,
) -> tuple[FittedMode | None, float]:
    """Is there a mode within +/- window (relative) of f_hz? (the mode or None, p).

    The record's significant modes are fitted first (as fit_modes); a mode already among
    them inside the window answers at once. Otherwise one more mode, held inside the
    window, is added and tested; the search now covers only the window's 2 * width * T
    frequencies, so a mode too weak for the whole band's test can pass here. `base` is
    fit_modes' answer on the same record, when the caller has it; `floor` as there.
    """
    base = base or fit_modes(t, Y, masks, alpha=alpha, floor=floor)
    for m in base.modes:
        if abs(m.frequency_hz - f_hz) <= window * f_hz:
            return m, m.p_value
    ch = _Channels.of(t, Y, masks)
    k = len(base.modes)
    theta0 = theta_of([(m.frequency_hz, m.damping_ratio) for m in base.modes])
    sd = np.asarray(base.noise_sd)
    _, res0, _ = _project(ch, theta0, 1 / sd)
    rss0 = _rss(res0)
    lo, hi = _bounds(k + 1)
    lo[-2], hi[-2] = TWO_PI * f_hz * (1 - window), TWO_PI * f_hz * (1 + window)
    best = None
    # a few starts across the window: the window holds a couple of periodogram lobes
    for f0 in f_hz * (1 + window * np.array([-0.6, -0.2, 0.2, 0.6, 0.0])):
        fit = fit_theta(ch, np.concatenate([theta0, [TWO_PI * f0, 0.0]]), 1 / sd, lo, hi)
        if best is None or fit.cost < best.cost:
            best = fit
    c_new, r_new, _ = _project(ch, best.x, 1 / sd)
    rss_new = _rss(r_new)
    sd_new = _sd(rss_new, ch, k + 1)
    drop = float(np.sum((rss0 - rss_new) / sd_new**2))
    p = p_value(drop, ch.n, 2 * window * f_hz * ch.span * 2)
    cov = _covariance(ch, best.x, 1 / sd_new, lo, hi)
    mode = _modes(ch, best.x, c_new, cov, [*[m.p_value for m in base.modes], p])[-1]
    return (mode if p < alpha and mode.amplitude >= floor else None), p
