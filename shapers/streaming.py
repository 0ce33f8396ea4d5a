"""Real-time shaping of a sampled command, one sample at a time."""

from __future__ import annotations

import math

import numpy as np

from .sequence import ImpulseSequence

# StreamingShaper.state's layout, for a compiled stepper (the live crane's drive chain
# advances many samples per call with exactly the rule of step()):
#   ints   [K, LAST, SIZE, REACH]: samples pushed, index of the newest non-zero one,
#          ring size, samples the taps read
#   floats [TOTAL]: running sum of every sample
#   buf[k % SIZE] the sample k, sums[k % SIZE] the running sum after it
#   taps (whole sample delay m, weight on sample k - m, weight on sample k - m - 1)
K, LAST, SIZE, REACH = range(4)
TOTAL = 0


class StreamingShaper:
    """Shapes u[k] as it arrives: y[k] = sum_i A_i u(t_k - t_i).

    Delays between samples are linearly interpolated, the same rule as
    ImpulseSequence.apply, so streaming and offline results agree to rounding.
    A ring buffer holds the history (at least what the impulses reach); the cost per
    sample is O(impulses). retune() swaps the impulses over the same history.
    The state is numpy arrays (see `state`), so a compiled caller can push samples.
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
        size = max(self._reach, int(np.ceil(history_s / dt)) + 2)
        self._ints = np.array([0, -size, size, self._reach], np.int64)
        self._floats = np.zeros(1)
        self._buf = np.zeros(size)
        self._sums = np.zeros(size)  # the running sum after each buffered sample

    @property
    def state(self) -> tuple[np.ndarray, ...]:
        """(ints, floats, buf, sums, tap_m, tap_w0, tap_w1), the arrays a compiled caller
        advances in place by the rule of step() (layout at the top of this module). They
        are replaced by retune() and reset(): take them afresh for each batch."""
        return (self._ints, self._floats, self._buf, self._sums,
                self._tap_m, self._tap_w0, self._tap_w1)  # fmt: skip

    @property
    def _k(self) -> int:
        return int(self._ints[K])

    @property
    def _size(self) -> int:
        return int(self._ints[SIZE])

    def _set_taps(self, seq: ImpulseSequence) -> None:
        whole, frac = np.divmod(seq.times / self.dt, 1.0)
        self._tap_m = whole.astype(np.int64)
        self._tap_w0 = np.asarray(seq.amplitudes * (1.0 - frac), float)
        self._tap_w1 = np.asarray(seq.amplitudes * frac, float)
        self._reach = int(whole.max()) + 2  # samples the taps read
        self.seq = seq

    def retune(self, seq: ImpulseSequence) -> None:
        """New impulses over the same history (a shaper that follows drifting modes).
        The output stays a weighted sum of past inputs with the same gain, so a steady
        input comes out unchanged and retuning mid-move never leaves the axis creeping.
        Should the new taps reach past the history kept, the oldest kept sample stands
        in for the older ones."""
        self._set_taps(seq)
        self._ints[REACH] = self._reach
        if self._reach <= self._size:
            return
        k, old, size = self._k, self._size, self._reach
        buf, sums = np.zeros(size), np.zeros(size)
        known = min(old, k)
        oldest = self._buf[(k - known) % old] if known else 0.0
        base = self._sums[(k - known) % old] if known else 0.0  # running sum at the oldest
        n = np.arange(1, size + 1)  # sample k - n
        kept = n <= known
        buf[(k - n[kept]) % size] = self._buf[(k - n[kept]) % old]
        sums[(k - n[kept]) % size] = self._sums[(k - n[kept]) % old]
        buf[(k - n[~kept]) % size] = oldest
        sums[(k - n[~kept]) % size] = base - oldest * (n[~kept] - known)
        self._buf, self._sums = buf, sums
        self._ints[SIZE] = size

    def reset(self) -> None:
        """Forget the history (as if every earlier sample were 0)."""
        size = self._size
        self._buf = np.zeros(size)
        self._sums = np.zeros(size)
        self._ints[:] = (0, -size, size, self._reach)
        self._floats[TOTAL] = 0.0

    def _windows(self, n: np.ndarray) -> np.ndarray:
        """Sums of the newest n samples pushed (fewer if fewer were), for each n."""
        k, size = self._k, self._size
        total = float(self._floats[TOTAL])
        if k == 0:
            return np.zeros(n.shape)
        older = self._sums[(k - 1 - np.minimum(n, k)) % size]  # the running sum before them
        return np.where(n <= 0, 0.0, np.where(n >= k, total, total - older))

    def pending(self, future_sum: float = 0.0) -> float:
        """The sum of every output still to come, if the inputs from now on sum to
        future_sum (and end): each impulse has yet to act on the newest samples its
        delay spans. Times dt, it is the distance a velocity command still covers."""
        m = self._tap_m
        out = self._tap_w0 @ self._windows(m) + self._tap_w1 @ self._windows(m + 1)
        return float(out) + self.seq.gain * future_sum

    @property
    def quiet(self) -> bool:
        """True when no buffered sample can still produce output (all history is 0).

        The output alone cannot tell: a +1/-1 shaper's output is 0 between its pulses
        while later impulses have yet to act."""
        return int(self._ints[K] - self._ints[LAST]) >= self._reach

    @property
    def empty(self) -> bool:
        """True when the whole kept history is 0 (stronger than quiet: a retune to a
        longer sequence would still find nothing). Pushing zeros then changes nothing."""
        return int(self._ints[K] - self._ints[LAST]) >= self._size

    def step(self, u: float) -> float:
        """Push one command sample, return the shaped sample."""
        if not math.isfinite(u):
            raise ValueError("command sample must be finite")
        ints, buf = self._ints, self._buf
        k, size = int(ints[K]), int(ints[SIZE])
        buf[k % size] = u
        self._floats[TOTAL] += u
        self._sums[k % size] = self._floats[TOTAL]
        if u != 0.0:
            ints[LAST] = k
        out = 0.0
        for m, w0, w1 in zip(self._tap_m.tolist(), self._tap_w0.tolist(), self._tap_w1.tolist()):
            i = k - m
            if i >= 0:
                out += w0 * buf[i % size]
                if i >= 1 and w1 != 0.0:
                    out += w1 * buf[(i - 1) % size]
        ints[K] = k + 1
        return float(out)
