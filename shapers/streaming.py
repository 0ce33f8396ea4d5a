"""Real-time shaping of a sampled command, one sample at a time."""

from __future__ import annotations

import math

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
        # plain Python floats: for a handful of taps this beats numpy's per-call cost
        self._taps = [
            (int(m), float(a * (1.0 - f)), float(a * f))
            for m, f, a in zip(whole, frac, seq.amplitudes, strict=True)
        ]
        self._size = int(whole.max()) + 2
        self._buf = [0.0] * self._size
        self._k = 0
        self._last_nonzero = -self._size  # index of the newest non-zero sample

    def reset(self) -> None:
        """Forget the history (as if every earlier sample were 0)."""
        self._buf = [0.0] * self._size
        self._k = 0
        self._last_nonzero = -self._size

    @property
    def quiet(self) -> bool:
        """True when no buffered sample can still produce output (all history is 0).

        The output alone cannot tell: a +1/-1 shaper's output is 0 between its pulses
        while later impulses have yet to act."""
        return self._k - self._last_nonzero >= self._size

    def step(self, u: float) -> float:
        """Push one command sample, return the shaped sample."""
        if not math.isfinite(u):
            raise ValueError("command sample must be finite")
        k = self._k
        size = self._size
        buf = self._buf
        buf[k % size] = u
        if u != 0.0:
            self._last_nonzero = k
        out = 0.0
        for m, w0, w1 in self._taps:
            i = k - m
            if i >= 0:
                out += w0 * buf[i % size]
                if i >= 1 and w1 != 0.0:
                    out += w1 * buf[(i - 1) % size]
        self._k = k + 1
        return out
