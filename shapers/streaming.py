"""Real-time shaping of a sampled command, one sample at a time."""

from __future__ import annotations

import math

import numpy as np

from .sequence import ImpulseSequence


class StreamingShaper:
    """Shapes u[k] as it arrives: y[k] = sum_i A_i u(t_k - t_i).

    Delays between samples are linearly interpolated, the same rule as
    ImpulseSequence.apply, so streaming and offline results agree to rounding.
    A ring buffer holds the history (at least what the impulses reach); the cost per
    sample is O(impulses). retune() swaps the impulses over the same history.
    """

    def __init__(self, seq: ImpulseSequence, dt: float, history_s: float = 0.0) -> None:
        """history_s: keep at least this much input history, so that a retune() to a
        longer sequence still sees the inputs its later impulses act on."""
        if not np.isfinite(dt) or dt <= 0:
            raise ValueError("dt must be a positive number of seconds")
        if not np.isfinite(history_s) or history_s < 0:
            raise ValueError("history_s must be a non-negative number of seconds")
        self.dt = float(dt)
        self._set_taps(seq)
        self._size = max(self._reach, int(np.ceil(history_s / dt)) + 2)
        self._buf = [0.0] * self._size
        self._k = 0
        self._last_nonzero = -self._size  # index of the newest non-zero sample
        self._total = 0.0  # running sum of every sample: pending() takes window sums
        self._sums = [0.0] * self._size  # the running sum after each buffered sample

    def _set_taps(self, seq: ImpulseSequence) -> None:
        whole, frac = np.divmod(seq.times / self.dt, 1.0)
        # plain Python floats: for a handful of taps this beats numpy's per-call cost
        self._taps = [
            (int(m), float(a * (1.0 - f)), float(a * f))
            for m, f, a in zip(whole, frac, seq.amplitudes, strict=True)
        ]
        self._reach = int(whole.max()) + 2  # samples the taps read
        self.seq = seq

    def retune(self, seq: ImpulseSequence) -> None:
        """New impulses over the same history (a shaper that follows drifting modes).
        The output stays a weighted sum of past inputs with the same gain, so a steady
        input comes out unchanged and retuning mid-move never leaves the axis creeping.
        Should the new taps reach past the history kept, the oldest kept sample stands
        in for the older ones."""
        self._set_taps(seq)
        if self._reach <= self._size:
            return
        k, old, size = self._k, self._size, self._reach
        buf, sums = [0.0] * size, [0.0] * size
        known = min(old, k)
        oldest = self._buf[(k - known) % old] if known else 0.0
        base = self._sums[(k - known) % old] if known else 0.0  # running sum at the oldest
        for n in range(1, size + 1):  # sample k - n
            if n <= known:
                buf[(k - n) % size] = self._buf[(k - n) % old]
                sums[(k - n) % size] = self._sums[(k - n) % old]
            else:
                buf[(k - n) % size] = oldest
                sums[(k - n) % size] = base - oldest * (n - known)
        self._buf, self._sums, self._size = buf, sums, size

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
        return self._k - self._last_nonzero >= self._reach

    @property
    def empty(self) -> bool:
        """True when the whole kept history is 0 (stronger than quiet: a retune to a
        longer sequence would still find nothing). Pushing zeros then changes nothing."""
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
