"""The impulse sequence: the one value every shaper in this package returns."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

# Impulses closer than this (s) are one impulse: convolution produces exact
# coincidences only up to float rounding.
MERGE_TOL_S = 1e-9


def _as_1d(values: object, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D list of numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite numbers (no NaN or inf)")
    return arr


@dataclass(frozen=True, eq=False)
class ImpulseSequence:
    """Impulses (t_i [s], A_i) with t_1 = 0 and strictly increasing times."""

    times: np.ndarray
    amplitudes: np.ndarray

    def __post_init__(self) -> None:
        t = _as_1d(self.times, "times")
        a = _as_1d(self.amplitudes, "amplitudes")
        if t.size == 0:
            raise ValueError("an impulse sequence needs at least one impulse")
        if t.size != a.size:
            raise ValueError(f"times has {t.size} entries but amplitudes has {a.size}")
        if abs(t[0]) > MERGE_TOL_S:
            raise ValueError(f"the first impulse must be at t = 0, got t_1 = {t[0]:g} s")
        if np.any(np.diff(t) <= 0):
            raise ValueError("impulse times must be strictly increasing (sorted, no repeats)")
        t = t.copy()
        t[0] = 0.0
        t.setflags(write=False)
        a = a.copy()
        a.setflags(write=False)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "amplitudes", a)

    # -- construction -------------------------------------------------------------
    @classmethod
    def from_unsorted(cls, times: object, amplitudes: object) -> ImpulseSequence:
        """Sort, shift so t_1 = 0, and merge coincident impulses (drops zero ones)."""
        t = _as_1d(times, "times")
        a = _as_1d(amplitudes, "amplitudes")
        if t.size != a.size or t.size == 0:
            raise ValueError("times and amplitudes must be non-empty and of equal length")
        order = np.argsort(t, kind="stable")
        t, a = t[order], a[order]
        t = t - t[0]
        merged_t: list[float] = [t[0]]
        merged_a: list[float] = [a[0]]
        for ti, ai in zip(t[1:], a[1:], strict=True):
            if ti - merged_t[-1] <= MERGE_TOL_S:
                merged_a[-1] += ai
            else:
                merged_t.append(ti)
                merged_a.append(ai)
        mt, ma = np.array(merged_t), np.array(merged_a)
        scale = max(np.max(np.abs(ma)), 1.0)
        keep = np.abs(ma) > 1e-12 * scale
        keep[0] = True  # the sequence starts at t = 0 by definition
        mt, ma = mt[keep], ma[keep]
        return cls(mt - mt[0], ma)

    @classmethod
    def impulse(cls) -> ImpulseSequence:
        """The identity: one unit impulse at t = 0."""
        return cls(np.array([0.0]), np.array([1.0]))

    # -- algebra ------------------------------------------------------------------
    def convolve(self, other: ImpulseSequence) -> ImpulseSequence:
        """Convolution: times add, amplitudes multiply, coincident impulses merge."""
        t = (self.times[:, None] + other.times[None, :]).ravel()
        a = (self.amplitudes[:, None] * other.amplitudes[None, :]).ravel()
        return ImpulseSequence.from_unsorted(t, a)

    def __mul__(self, other: ImpulseSequence) -> ImpulseSequence:
        return self.convolve(other)

    def normalized(self) -> ImpulseSequence:
        """Scaled so the amplitudes sum to 1."""
        s = float(np.sum(self.amplitudes))
        if abs(s) < 1e-12:
            raise ValueError("amplitudes sum to zero; this sequence cannot be normalized")
        return ImpulseSequence(self.times, self.amplitudes / s)

    @property
    def duration(self) -> float:
        """Time of the last impulse, s (how much the shaper lengthens a move)."""
        return float(self.times[-1])

    @property
    def n(self) -> int:
        return int(self.times.size)

    @property
    def gain(self) -> float:
        """Sum of amplitudes (1 for a shaper that keeps the move distance)."""
        return float(np.sum(self.amplitudes))

    # -- signals ------------------------------------------------------------------
    def apply(self, signal: object, dt: float) -> np.ndarray:
        """Shape a signal sampled every dt s (value before t=0 taken as 0).

        Delays that fall between samples are linearly interpolated, exactly as the
        streaming filter does, so both give the same samples.
        """
        u = _as_1d(signal, "signal")
        if not dt > 0:
            raise ValueError("dt must be positive")
        out = np.zeros_like(u)
        k = np.arange(u.size)
        for ti, ai in zip(self.times, self.amplitudes, strict=True):
            m, frac = divmod(ti / dt, 1.0)
            m = int(m)
            # u(t_k - t_i) = (1-frac) u[k-m] + frac u[k-m-1]
            for shift, w in ((m, 1.0 - frac), (m + 1, frac)):
                if w == 0.0 or shift >= u.size:
                    continue
                src = k - shift
                valid = src >= 0
                out[valid] += ai * w * u[src[valid]]
        return out

    # -- serialization ------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "times": [float(t) for t in self.times],
            "amplitudes": [float(a) for a in self.amplitudes],
            "duration_s": self.duration,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_dict(cls, data: dict) -> ImpulseSequence:
        if not isinstance(data, dict) or "times" not in data or "amplitudes" not in data:
            raise ValueError("an impulse sequence needs 'times' and 'amplitudes'")
        return cls(np.asarray(data["times"], float), np.asarray(data["amplitudes"], float))

    @classmethod
    def from_json(cls, text: str) -> ImpulseSequence:
        return cls.from_dict(json.loads(text))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ImpulseSequence):
            return NotImplemented
        return bool(
            self.n == other.n
            and np.allclose(self.times, other.times, rtol=0, atol=1e-12)
            and np.allclose(self.amplitudes, other.amplitudes, rtol=0, atol=1e-12)
        )

    def __hash__(self) -> int:
        return hash((self.times.tobytes(), self.amplitudes.tobytes()))

    def __repr__(self) -> str:
        pairs = ", ".join(f"({t:.4f}, {a:+.4f})" for t, a in zip(self.times, self.amplitudes))
        return f"ImpulseSequence([{pairs}])"
