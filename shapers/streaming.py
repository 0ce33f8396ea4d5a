"""Real-time shaping of a sampled command, one sample at a time."""

from __future__ import annotations

import numpy as np

from .sequence import ImpulseSequence


class StreamingShaper:
    """Shapes u[k] as it arrives: y[k] = sum_i A_i u(t_k - t_i).

    Delays between samples are linearly interpolated, the same rule as
    ImpulseSequence.apply, so streaming and offline results agree to rounding.
    A ring buffer holds just enough history; the cost per sample is O(impulses).
    """

    def __init__(self, seq: ImpulseSequence, dt: float) -> None:
        if not np.isfinite(dt) or dt <= 0:
            raise ValueError("dt must be a positive number of seconds")
        self.seq = seq
        self.dt = float(dt)
        whole, frac = np.divmod(seq.times / dt, 1.0)
        self._shift = whole.astype(np.int64)
        self._w0 = seq.amplitudes * (1.0 - frac)
        self._w1 = seq.amplitudes * frac
        self._size = int(self._shift.max()) + 2
        self._buf = np.zeros(self._size)
        self._k = 0

    def reset(self) -> None:
        """Forget the history (as if every earlier sample were 0)."""
        self._buf[:] = 0.0
        self._k = 0

    def step(self, u: float) -> float:
        """Push one command sample, return the shaped sample."""
        if not np.isfinite(u):
            raise ValueError("command sample must be finite")
        k = self._k
        self._buf[k % self._size] = u
        i0 = (k - self._shift) % self._size
        i1 = (k - self._shift - 1) % self._size
        h0 = np.where(k - self._shift >= 0, self._buf[i0], 0.0)
        h1 = np.where(k - self._shift - 1 >= 0, self._buf[i1], 0.0)
        self._k = k + 1
        return float(np.dot(self._w0, h0) + np.dot(self._w1, h1))
