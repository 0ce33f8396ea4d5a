"""A linear "crane" the tests define themselves: modes of their own choosing, driven by
any shaper through superposition, measured by a noisy camera. The truth is known
exactly, without the plant or the estimator under test."""

from __future__ import annotations

import numpy as np

RATE_HZ = 30.0


def response(shaper, modes, t: np.ndarray) -> np.ndarray:
    """Samples x channels after the shaper's last impulse: each impulse A_i at t_i starts
    a_jk e^{-zeta w (t - t_i)} cos(w_d (t - t_i)) in every mode k on channel j."""
    times = np.zeros(1) if shaper is None else np.asarray(shaper.times)
    amps = np.ones(1) if shaper is None else np.asarray(shaper.amplitudes)
    tt = t[:, None] + times[-1] - times[None, :]  # time since each impulse
    out = np.zeros((t.size, len(modes[0][2])))
    for f, zeta, shape in modes:
        w = 2 * np.pi * f
        wd = w * np.sqrt(1 - zeta**2)
        resp = (amps * np.exp(-zeta * w * tt) * np.cos(wd * tt)).sum(axis=1)
        out += resp[:, None] * np.asarray(shape)[None, :]
    return out


def camera(Y: np.ndarray, sd: float, seed: int, dropouts: int = 10) -> np.ndarray:
    """White noise of this sd on every channel, and dropout spans read as exact zeros."""
    rng = np.random.default_rng(seed)
    Y = Y + rng.normal(0.0, sd, Y.shape)
    for _ in range(dropouts):
        j = rng.integers(0, Y.shape[1])
        start = int(rng.integers(0, Y.shape[0] - 12))
        Y[start : start + int(rng.integers(3, 12)), j] = 0.0
    return Y


def recorder(modes, sd: float, seed: int, record_s: float = 60.0):
    """record(run, k) for issi.run_procedure: run k's response, its own noise."""
    t = np.arange(0.0, record_s, 1 / RATE_HZ)

    def record(run, k):
        return t, camera(response(run.shaper, modes, t), sd, seed + 101 * k)

    return record


def residual_v(shaper, f_hz: float, zeta: float = 0.0) -> float:
    """V of a shaper at one mode (Singer & Seering's residual vibration), from scratch."""
    w = 2 * np.pi * f_hz
    wd = w * np.sqrt(1 - zeta**2)
    t, a = np.asarray(shaper.times), np.asarray(shaper.amplitudes)
    e = a * np.exp(zeta * w * (t - t[-1]))
    return float(np.hypot((e * np.cos(wd * t)).sum(), (e * np.sin(wd * t)).sum()) / a.sum())
