"""Modal estimators for a measured free response: FFT peaks, and damped sinusoids.

The FFT peak picker is the thesis' method (applied to the raw record, dropout zeros
and all). The parametric estimator treats dropouts as missing: it fits
    y(t) = c + sum_k e^{-s_k t} (a_k cos w_k t + b_k sin w_k t)
to the valid samples only, by variable projection (the amplitudes are linear and
solved exactly for each trial of the frequencies and decays), seeded from the FFT of
the gap-filled record, and adds modes while the fit improves by more than the noise.
Frequencies come with 1-sigma uncertainties from the Gauss-Newton covariance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import find_peaks

from app.sysid.camera import dropout_mask

AMPLITUDE_FLOOR = 0.01  # modes under 1 % of the largest are not reported
MIN_GAIN = 0.8  # a new mode must remove at least 20 % of the residual sum of squares


@dataclass(frozen=True)
class ModeEstimate:
    frequency_hz: float
    damping_ratio: float | None
    amplitude: float
    frequency_sd_hz: float | None = None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def fft_peaks(
    t: np.ndarray, y: np.ndarray, n_max: int = 6, f_lo: float = 0.1, f_hi: float = 3.0,
    rel_height: float = 0.02,
) -> list[ModeEstimate]:  # fmt: skip
    """Spectral peaks (Hann window, 16x zero padding, parabolic refinement)."""
    f, spec = _spectrum(t, y)
    band = (f >= f_lo) & (f <= f_hi)
    idx = np.nonzero(band)[0]
    s = spec[idx]
    peaks, props = find_peaks(s, height=rel_height * s.max(), prominence=rel_height * s.max())
    order = np.argsort(s[peaks])[::-1][:n_max]
    out = []
    for p in sorted(peaks[order]):
        k = idx[p]
        a, b, c = np.log(spec[k - 1 : k + 2] + 1e-300)
        shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        fk = f[k] + shift * (f[1] - f[0])
        out.append(ModeEstimate(float(fk), None, float(spec[k])))
    return out


def _spectrum(t: np.ndarray, y: np.ndarray, pad: int = 16) -> tuple[np.ndarray, np.ndarray]:
    dt = float(np.median(np.diff(t)))
    w = np.hanning(y.size)
    nfft = pad * int(2 ** np.ceil(np.log2(y.size)))
    # scaled so a steady sinusoid of amplitude A peaks at A
    spec = np.abs(np.fft.rfft((y - y.mean()) * w, nfft)) * 2 / np.sum(w)
    return np.fft.rfftfreq(nfft, dt), spec


def amplitude_spectrum(
    t: np.ndarray, y: np.ndarray, f_hi: float = 2.0, pad: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """(f, amplitude) up to f_hi of the raw record, as the FFT peak picker sees it."""
    f, spec = _spectrum(t, y, pad)
    keep = f <= f_hi
    return f[keep], spec[keep]


def _basis(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    cols = [np.ones_like(t)]
    for w, s in theta.reshape(-1, 2):
        e = np.exp(-s * t)
        cols += [e * np.cos(w * t), e * np.sin(w * t)]
    return np.column_stack(cols)


def _fit(t: np.ndarray, y: np.ndarray, theta0: np.ndarray):
    def resid(theta: np.ndarray) -> np.ndarray:
        A = _basis(t, theta)
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        return A @ coef - y

    lo = np.tile([2 * np.pi * 0.02, -0.05], theta0.size // 2)
    hi = np.tile([2 * np.pi * 10.0, 5.0], theta0.size // 2)
    res = least_squares(
        resid, np.clip(theta0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), x_scale="jac"
    )
    return res


def damped_sinusoids(
    t: np.ndarray, y: np.ndarray, n_max: int = 5, f_lo: float = 0.1, f_hi: float = 3.0,
    mask: np.ndarray | None = None,
) -> list[ModeEstimate]:  # fmt: skip
    """Modes of a free response with dropouts masked out (see module doc)."""
    m = dropout_mask(y) if mask is None else np.asarray(mask, bool)
    tv, yv = t[m] - t[0], y[m]
    # seed frequencies from the FFT of the record with the gaps filled linearly
    filled = np.interp(t, t[m], y[m])
    seeds = fft_peaks(t, filled, n_max=n_max + 3, f_lo=f_lo, f_hi=f_hi, rel_height=0.005)
    seeds = sorted(seeds, key=lambda e: -e.amplitude)
    theta = np.zeros(0)
    best = None
    rss_prev = float(np.sum((yv - yv.mean()) ** 2))
    n = yv.size
    for s in seeds:
        if best is not None and len(best[0]) // 2 >= n_max:
            break
        trial = np.concatenate([theta, [2 * np.pi * s.frequency_hz, 0.02]])
        res = _fit(tv, yv, trial)
        rss = float(np.sum(res.fun**2))
        k = trial.size + 1 + trial.size  # nonlinear + linear parameters
        # keep the mode only if it pays for its 4 parameters (BIC) and explains a real
        # share of what is left (noise-free records would otherwise take any wiggle)
        bic = n * np.log(max(rss, 1e-300) / n) + k * np.log(n)
        if best is None or (bic < best[2] and rss < MIN_GAIN * rss_prev):
            theta = res.x
            best = (res.x, res, bic)
            rss_prev = rss
    if best is None:
        return []
    theta, res, _ = best
    sigma2 = rss_prev / max(n - theta.size * 2 - 1, 1)
    try:
        cov = np.linalg.inv(res.jac.T @ res.jac) * sigma2
        sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        sd = np.full(theta.size, np.nan)
    A = _basis(tv, theta)
    coef, *_ = np.linalg.lstsq(A, yv, rcond=None)
    out = []
    for k, (w, s) in enumerate(theta.reshape(-1, 2)):
        if not (f_lo <= w / (2 * np.pi) <= f_hi):
            continue
        wn = np.hypot(w, s)
        amp = float(np.hypot(coef[1 + 2 * k], coef[2 + 2 * k]))
        out.append(
            ModeEstimate(
                float(wn / (2 * np.pi)), float(s / wn), amp, float(sd[2 * k] / (2 * np.pi))
            )
        )
    top = max((e.amplitude for e in out), default=0.0)
    out = [e for e in out if e.amplitude >= AMPLITUDE_FLOOR * top]
    return sorted(out, key=lambda e: e.frequency_hz)
