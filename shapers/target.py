"""The design target: one mode a shaper is designed for (the one type for it)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .vibration import check_mode

ROLES = ("suppress", "amplify")
# A mode to design for: 1 mHz to 500 Hz. Crane modes are 0.05-5 Hz; beyond 500 Hz (the
# Nyquist rate of a 1 kHz controller) no sampled shaper can act, and a frequency near
# float's limits designs impulses that collapse onto t = 0.
TARGET_HZ = (1e-3, 500.0)


@dataclass(frozen=True)
class TargetMode:
    """A mode to design for: natural frequency (Hz), damping ratio, and its role.

    role: "suppress" (every type) or "amplify" (SMA). bound: an optional V bound
    for this mode alone (SMA's V_j or V_a; None takes the design's parameter).
    band_hz: an explicit (low, high) frequency band for SI instead of
    +/- insensitivity around frequency_hz.
    """

    frequency_hz: float
    damping_ratio: float = 0.0
    role: str = "suppress"
    bound: float | None = None
    band_hz: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        check_mode(self.frequency_hz, self.damping_ratio)
        lo, hi = TARGET_HZ
        if not lo <= self.frequency_hz <= hi:
            raise ValueError(
                f"frequency must be within {lo:g}-{hi:g} Hz, got {self.frequency_hz!r}"
            )
        if self.role not in ROLES:
            raise ValueError(f"role must be one of {ROLES}, got {self.role!r}")
        if self.bound is not None and (not np.isfinite(self.bound) or self.bound < 0):
            raise ValueError(f"a mode's V bound must be >= 0, got {self.bound!r}")
        if self.band_hz is not None:
            lo, hi = (float(x) for x in self.band_hz)
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
                raise ValueError(f"a band needs 0 < low <= high Hz, got {self.band_hz!r}")
            object.__setattr__(self, "band_hz", (lo, hi))
