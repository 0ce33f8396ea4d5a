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
        self._total = 0.0  # running sum of every sample: pending() takes window sums
        self._sums = [0.0] * self._size  # the running sum after each buffered sample

    def reset(self) -> None:
        """Forget the history (as if every earlier sample were 0)."""
        self._buf = [0.0] * self._size
        self._k = 0
        self._last_nonzero = -self._size
        self._total = 0.0
        self._sums = [0.0] * self._size

    def _window(self, n: int) -> float:
        """Sum of the newest n samples pushed (fewer if fewer were)."""
        k, size = self._k, self._size
        if n <= 0 or k == 0:
            return 0.0
        if n >= k:
            return self._total
        return self._total - self._sums[(k - 1 - n) % size]

    def pending(self, future_sum: float = 0.0) -> float:
        """The sum of every output still to come, if the inputs from now on sum to
        future_sum (and end): each impulse has yet to act on the newest samples its
        delay spans. Times dt, it is the distance a velocity command still covers."""
        out = 0.0
        for m, w0, w1 in self._taps:
            out += w0 * self._window(m) + w1 * self._window(m + 1)
        return out + self.seq.gain * future_sum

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
        self._total += u
        self._sums[k % size] = self._total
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
