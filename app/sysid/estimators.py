"""Modal estimators for one measured free response: FFT peaks, and damped sinusoids.

The FFT peak picker is the thesis' method (applied to the raw record, dropout zeros
and all). The parametric estimator is `modal_fit.fit_modes` on one channel: damped
sinusoids fitted to the valid samples only, each mode kept when it passes a
significance test against the record's own noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    from scipy.signal import find_peaks  # 0.35 s to import: only the FFT path needs it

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


def hooks_spectrum_pct(
    t: np.ndarray, y1: np.ndarray, y2: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """Both hooks' amplitude spectra together (root sum square), in percent of the
    peak; None for a record with no motion."""
    f, a1 = amplitude_spectrum(t, y1)
    _, a2 = amplitude_spectrum(t, y2)
    a = np.hypot(a1, a2)
    if a.size == 0 or not np.isfinite(a).all() or a.max() <= 0:
        return None
    return f, 100.0 * a / a.max()


def damped_sinusoids(
    t: np.ndarray, y: np.ndarray, f_lo: float = 0.1, f_hi: float = 3.0,
    mask: np.ndarray | None = None,
) -> list:  # fmt: skip
    """The significant modes of one channel (`modal_fit.fit_modes` with C = 1)."""
    from app.sysid.modal_fit import fit_modes

    return fit_modes(t, np.asarray(y)[:, None], None if mask is None else
                     np.asarray(mask)[:, None], f_lo, f_hi).modes  # fmt: skip
