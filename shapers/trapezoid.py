"""Bang-coast-bang moves as impulse sequences: the trapezoidal shaper."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sequence import ImpulseSequence


@dataclass(frozen=True)
class BcbTiming:
    """Timing of a BCB move: accelerate t_a, coast t_c, decelerate t_a (s)."""

    accel_time: float
    coast_time: float
    peak_velocity: float

    @property
    def duration(self) -> float:
        return 2 * self.accel_time + self.coast_time


def bcb_timing(distance: float, accel: float, v_max: float) -> BcbTiming:
    """Trapezoidal velocity at accel (m/s^2) and v_max (m/s); triangular if short."""
    for name, v in (("distance", distance), ("accel", accel), ("v_max", v_max)):
        if not np.isfinite(v):
            raise ValueError(f"{name} must be finite")
    if accel <= 0 or v_max <= 0:
        raise ValueError("accel and v_max must be positive")
    d = abs(distance)
    if d == 0:
        raise ValueError("a BCB move needs a non-zero distance")
    if d <= v_max**2 / accel:  # never reaches v_max
        ta = float(np.sqrt(d / accel))
        return BcbTiming(ta, 0.0, accel * ta)
    ta = v_max / accel
    return BcbTiming(ta, d / v_max - ta, v_max)


def trapezoid_shaper(distance: float, accel: float, v_max: float) -> ImpulseSequence:
    """Impulses (+1, -1, -1, +1) at (0, t_a, t_a+t_c, 2t_a+t_c).

    Convolved with a ramp of slope accel it gives the BCB velocity profile. The
    amplitudes sum to zero; its V is relative to one unit impulse.
    """
    tm = bcb_timing(distance, accel, v_max)
    ta, tc = tm.accel_time, tm.coast_time
    return ImpulseSequence.from_unsorted([0.0, ta, ta + tc, 2 * ta + tc], [1.0, -1.0, -1.0, 1.0])


def half_bcb_shaper(accel_time: float) -> ImpulseSequence:
    """The first two impulses of the trapezoid: accelerate for accel_time, then coast."""
    if not np.isfinite(accel_time) or accel_time <= 0:
        raise ValueError("accel_time must be positive")
    return ImpulseSequence(np.array([0.0, accel_time]), np.array([1.0, -1.0]))


def total_shaper(trapezoid: ImpulseSequence, shaper: ImpulseSequence) -> ImpulseSequence:
    """The move's trapezoid convolved with the input shaper."""
    return trapezoid.convolve(shaper)


def total_shaper_factor(
    trapezoid: ImpulseSequence, shaper: ImpulseSequence, freq_hz: float, zeta: float = 0.0
) -> float:
    """V of the total shaper at one mode (unit-impulse relative)."""
    from .vibration import residual_vibration

    return float(residual_vibration(total_shaper(trapezoid, shaper), freq_hz, zeta))
