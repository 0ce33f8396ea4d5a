"""One drive channel: operator command -> rate limit -> input shaper -> servo.

The operator's command (a held direction, or a queued fixed-step BCB profile) is
first limited to the axis' acceleration, so unshaped it is the usual trapezoid;
the shaper convolves it sample by sample; the servo then follows the shaped
velocity exactly (piecewise linear, so a constant acceleration per step), and
guards the travel limits. E-stop bypasses the shaper and brakes at full decel.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from plant import bcb_steps
from plant.drives import AxisServo
from shapers import ImpulseSequence, StreamingShaper


def bcb_velocity(distance: float, accel: float, v_max: float, h: float) -> list[float]:
    """Velocity samples every h s of a BCB move of `distance` m (sign = direction): the
    plant's own BCB acceleration steps (plant.bcb_steps), integrated."""
    times, jumps = bcb_steps(distance, accel, v_max)
    if times.size == 0:
        return []
    t = np.arange(1, int(np.ceil(times[-1] / h)) + 2) * h
    v = (jumps[None, :] * np.maximum(t[:, None] - times[None, :], 0.0)).sum(axis=1)
    v[np.abs(v) < 1e-12] = 0.0  # the ramps cancel after the move: exactly at rest
    return list(v)


def _history_s(seq: ImpulseSequence) -> float:
    """Input history to keep: twice the shaper, so that following the modes while the
    cables pay out (a longer shaper) still finds the inputs it acts on."""
    return 2.0 * seq.duration + 1.0


@dataclass
class AxisChannel:
    name: str
    servo: AxisServo  # the drive's limits and control law; its state lives in the simulator
    h: float
    state: Callable[[], tuple[float, float]] = lambda: (0.0, 0.0)  # (position, velocity)
    shaper: ImpulseSequence = field(default_factory=ImpulseSequence.impulse)
    shaping: bool = True
    limited: float = 0.0  # rate-limited operator command, m/s
    shaped: float = 0.0
    profile: list = field(default_factory=list)  # pending fixed-step velocity samples
    stopping: bool = False  # e-stop: braking, shaper bypassed

    def __post_init__(self) -> None:
        self._filter = StreamingShaper(self.shaper, self.h, _history_s(self.shaper))

    def set_shaper(self, seq: ImpulseSequence, enabled: bool) -> None:
        self.shaper = seq
        self.shaping = enabled
        self._filter = StreamingShaper(seq, self.h, _history_s(seq))

    def retune(self, seq: ImpulseSequence) -> None:
        """Change the shaper's impulses mid-move, keeping its history (hoisting)."""
        self.shaper = seq
        self._filter.retune(seq)

    @property
    def idle(self) -> bool:
        """At rest with nothing queued (safe to swap shapers or configuration): the
        shaper's history must be spent too, or a later impulse would still move it.
        (Spent history means a zero shaped command; unshaped, it is `limited`.)"""
        return (
            not self.profile
            and self.limited == 0.0
            and self.state()[1] == 0.0
            and (self._filter.quiet or not self.shaping)
        )

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaper in or out. Switched in at rest, its stale history (kept so a
        switch mid-move is smooth) would move the axis by itself: it is cleared."""
        if enabled and not self.shaping and self.limited == 0.0 and self.state()[1] == 0.0:
            self._filter.reset()
        self.shaping = enabled

    def queue_move(self, distance: float) -> None:
        self.profile.extend(
            bcb_velocity(distance, self.servo.max_accel, self.servo.max_velocity, self.h)
        )

    def predicted_stop(self) -> float:
        """Where the axis stops if its command ends now: the held direction released
        (the rate limiter ramps to 0 at max_accel) or the queued fixed step run out,
        and the shaper's pending impulses spent. The servo follows the shaped velocity
        exactly (piecewise linear), so this is the position plus the distance still
        commanded. Travel guards that would brake it earlier are not foreseen."""
        x, v = self.state()
        if self.stopping:  # e-stop braking at full deceleration, shaper bypassed
            return x + v * abs(v) / (2 * self.servo.max_accel)
        if self.profile:
            future = float(np.sum(self.profile))
        else:  # the samples of the ramp from `limited` down to 0, one dv per step
            dv = self.servo.max_accel * self.h
            n = int(abs(self.limited) // dv)
            future = float(np.sign(self.limited)) * (n * abs(self.limited) - dv * n * (n + 1) / 2)
        # the servo moves by the mean of two successive shaped samples each step: half a
        # step of the present one is still to come on top of the samples' sum
        if not self.shaping:
            return x + (future + 0.5 * self.limited) * self.h
        return x + (self._filter.pending(future) + 0.5 * self.shaped) * self.h

    def brake(self) -> None:
        """A supervisor (the separation guard) stops this axis: forget the command, so
        the channel's own state says what the drive does."""
        self.profile.clear()
        self.limited = 0.0
        self.shaped = 0.0
        self._filter.reset()

    def emergency_stop(self) -> None:
        self.stopping = True
        self.profile.clear()
        self.limited = 0.0
        self.shaped = 0.0
        self._filter.reset()

    def step(self, held: int) -> float:
        """Advance one step with held direction -1/0/+1; returns the drive acceleration."""
        s = self.servo
        x, v = self.state()
        if (held == 0 and v == 0.0 and self.limited == 0.0 and not self.profile
                and not self.stopping and self._filter.empty):  # fmt: skip
            # at rest with nothing commanded or pending: the full chain would give 0
            # (and push a 0 into an all-zero history); skip it, the most common tick
            self.shaped = 0.0
            return 0.0
        if self.stopping:
            a = s.accel_at(0.0, self.h, x, v)
            if v == 0.0 and a == 0.0:
                self.stopping = False
            return a
        if self.profile:
            target = self.profile.pop(0)
            self.limited = target
        else:
            target = held * s.max_velocity
            dv = s.max_accel * self.h
            self.limited += max(-dv, min(dv, target - self.limited))
        self.shaped = self._filter.step(self.limited) if self.shaping else self.limited
        if not self.shaping:
            self._filter.step(self.limited)  # keep history so switching on is smooth later
        return s.accel_at(self.shaped, self.h, x, v)
