"""A camera measuring a hook angle: sampling, white noise, and marker dropouts.

Thesis noise model (Miller 2015, sec. 5): white Gaussian noise scaled so its peak is
4 degrees on the hook angle. Or a plain SNR in dB (noise RMS = signal RMS / 10^(SNR/20)).
Dropouts: the camera loses the marker and reports exactly 0 for short spans, N times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    rate_hz: float = 30.0
    noise_peak_deg: float | None = None  # thesis scaling: max |noise| = this
    snr_db: float | None = None
    dropouts: int = 0
    dropout_s: tuple[float, float] = (0.1, 0.4)  # span lengths drawn uniformly, s
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.rate_hz > 0:
            raise ValueError("rate_hz: must be positive")
        if self.noise_peak_deg is not None and self.snr_db is not None:
            raise ValueError("give noise_peak_deg or snr_db, not both")
        if self.dropouts < 0:
            raise ValueError("dropouts: must be >= 0")

    def measure(self, t: np.ndarray, angle_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sample times, reported angles in degrees) over the span of t."""
        rng = np.random.default_rng(self.seed)
        ts = np.arange(t[0], t[-1], 1.0 / self.rate_hz)
        y = np.interp(ts, t, angle_deg)
        if self.noise_peak_deg is not None:
            n = rng.standard_normal(ts.size)
            y = y + n * (self.noise_peak_deg / np.max(np.abs(n)))
        elif self.snr_db is not None:
            rms = np.sqrt(np.mean((y - y.mean()) ** 2))
            y = y + rng.standard_normal(ts.size) * rms / 10 ** (self.snr_db / 20)
        for _ in range(self.dropouts):
            span = int(round(rng.uniform(*self.dropout_s) * self.rate_hz))
            start = int(rng.integers(0, max(1, ts.size - span)))
            y[start : start + span] = 0.0
        return ts, y


def dropout_mask(y: np.ndarray) -> np.ndarray:
    """True where a sample is real data; the camera's dropouts are exact zeros.

    A noisy real measurement is exactly 0.0 with probability ~0, so exact zeros are
    taken as missing (isolated ones too: they carry no information either way).
    """
    return np.asarray(y) != 0.0


def gaps(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index spans where mask is False."""
    m = np.concatenate([[True], np.asarray(mask, bool), [True]])
    d = np.diff(m.astype(int))
    starts = np.nonzero(d == -1)[0]
    stops = np.nonzero(d == 1)[0]
    return list(zip(starts.tolist(), stops.tolist()))
