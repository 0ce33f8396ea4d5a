"""One drive channel: operator command -> rate limit -> input shaper -> servo.

The operator's command (a held direction, or a queued fixed-step BCB profile) is
first limited to the axis' acceleration, so unshaped it is the usual trapezoid;
the shaper convolves it sample by sample; the servo then follows the shaped
velocity exactly (piecewise linear, so a constant acceleration per step), and
guards the travel limits. E-stop bypasses the shaper and brakes at full decel.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from app.live import chain
from plant import bcb_steps
from plant.drives import AxisServo
from shapers import ImpulseSequence, StreamingShaper


def bcb_velocity(distance: float, accel: float, v_max: float, h: float) -> np.ndarray:
    """Velocity samples every h s of a BCB move of `distance` m (sign = direction): the
    plant's own BCB acceleration steps (plant.bcb_steps), integrated."""
    times, jumps = bcb_steps(distance, accel, v_max)
    if times.size == 0:
        return np.zeros(0)
    t = np.arange(1, int(np.ceil(times[-1] / h)) + 2) * h
    v = (jumps[None, :] * np.maximum(t[:, None] - times[None, :], 0.0)).sum(axis=1)
    v[np.abs(v) < 1e-12] = 0.0  # the ramps cancel after the move: exactly at rest
    return v


def _history_s(seq: ImpulseSequence) -> float:
    """Input history to keep: twice the shaper, so that following the modes while the
    cables pay out (a longer shaper) still finds the inputs it acts on."""
    return 2.0 * seq.duration + 1.0


class AxisChannel:
    """One drive channel's state, owned here as arrays (app.live.chain advances them,
    many ticks per call). Per tick: a queued fixed-step profile sample, else the held
    direction rate-limited to max_accel, is the command; the streaming shaper (always
    fed, so switching it in mid-move is smooth) shapes it; the servo follows the shaped
    velocity within the limits. At rest with nothing commanded or pending a tick does
    nothing. E-stop bypasses the shaper and brakes at full deceleration."""

    def __init__(
        self,
        name: str,
        servo: AxisServo,
        h: float,
        state: Callable[[], tuple[float, float]] = lambda: (0.0, 0.0),
        drive: int = 0,
    ) -> None:
        """servo: the drive's limits (its state lives in the simulator; `state` reads
        (position, velocity)); drive: the plant drive index it commands."""
        self.name, self.servo, self.h, self.state = name, servo, h, state
        self.f, self.s = chain.new_state()
        self.f[chain.AMAX], self.f[chain.VMAX] = servo.max_accel, servo.max_velocity
        self.f[chain.LOWER], self.f[chain.UPPER] = servo.lower, servo.upper
        self.s[chain.DRIVE] = drive
        self.s[chain.SHAPING] = 1
        self._profile = np.zeros(0)  # pending fixed-step velocity samples from PPOS on
        self._starts: list[int] = []  # where each queued step begins in _profile
        self.shaper = ImpulseSequence.impulse()
        self._filter = StreamingShaper(self.shaper, self.h, _history_s(self.shaper))

    # the state, read by name
    @property
    def limited(self) -> float:
        """The rate-limited operator command, m/s."""
        return float(self.f[chain.LIMITED])

    @property
    def shaped(self) -> float:
        return float(self.f[chain.SHAPED])

    @property
    def shaping(self) -> bool:
        return bool(self.s[chain.SHAPING])

    @property
    def stopping(self) -> bool:
        """E-stop braking (shaper bypassed)."""
        return bool(self.s[chain.STOPPING])

    @property
    def profile(self) -> np.ndarray:
        """The fixed-step samples still queued."""
        return self._profile[self.s[chain.PPOS] : self.s[chain.PLEN]]

    def arrays(self) -> tuple:
        """The arrays chain.run_chain advances, in its argument order (fresh each batch:
        a retune or reset replaces the shaper's)."""
        return (self.f, self.s, self._profile, *self._filter.state)

    def set_shaper(self, seq: ImpulseSequence, enabled: bool) -> None:
        self.shaper = seq
        self.s[chain.SHAPING] = int(enabled)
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
            self.profile.size == 0
            and self.limited == 0.0
            and self.state()[1] == 0.0
            and (self._filter.quiet or not self.shaping)
        )

    def set_shaping(self, enabled: bool) -> None:
        """Switch the shaper in or out. Switched in at rest, its stale history (kept so a
        switch mid-move is smooth) would move the axis by itself: it is cleared."""
        if enabled and not self.shaping and self.limited == 0.0 and self.state()[1] == 0.0:
            self._filter.reset()
        self.s[chain.SHAPING] = int(enabled)

    @property
    def steps_waiting(self) -> int:
        """Queued fixed steps that have not begun yet."""
        return sum(1 for k in self._starts if k > self.s[chain.PPOS])

    def queue_move(self, distance: float) -> None:
        more = bcb_velocity(distance, self.servo.max_accel, self.servo.max_velocity, self.h)
        done = int(self.s[chain.PPOS])
        rest = self.profile
        self._starts = [k - done for k in self._starts if k > done] + [rest.size]
        self._profile = np.concatenate([rest, more])
        self.s[chain.PPOS], self.s[chain.PLEN] = 0, self._profile.size

    def predicted_stop(self, compiled: bool = False) -> float:
        """Where the axis stops if its command ends now: the held direction released
        (the rate limiter ramps to 0 at max_accel) or the queued fixed step run out,
        and the shaper's pending impulses spent. The servo follows the shaped velocity
        exactly (piecewise linear), so this is the position plus the distance still
        commanded. Travel guards that would brake it earlier are not foreseen.
        `compiled` skips the idle shortcut (to compile the whole computation up front)."""
        x, v = self.state()
        if self.idle and not compiled:  # the common case, cheap to tell: nothing moves it
            return x
        if self.stopping:  # e-stop braking at full deceleration, shaper bypassed
            return x + v * abs(v) / (2 * self.servo.max_accel)
        if self.profile.size:
            future = float(np.sum(self.profile))
        else:  # the samples of the ramp from `limited` down to 0, one dv per step
            dv = self.servo.max_accel * self.h
            n = int(abs(self.limited) // dv)
            future = float(np.sign(self.limited)) * (n * abs(self.limited) - dv * n * (n + 1) / 2)
        # the servo moves by the mean of two successive shaped samples each step: half a
        # step of the present one is still to come on top of the samples' sum
        if not self.shaping:
            return x + (future + 0.5 * self.limited) * self.h
        # the shaper's pending output (StreamingShaper.pending, compiled) plus what the
        # future samples give through it
        still = chain.pending(*self._filter.state) + self.shaper.gain * future
        return x + (still + 0.5 * self.shaped) * self.h

    def emergency_stop(self) -> None:
        """Brake at full deceleration, the command and the shaper's history forgotten
        (the separation guard's brake does the same inside app.live.chain)."""
        self.s[chain.STOPPING] = 1
        self.s[chain.PPOS] = self.s[chain.PLEN]
        self._starts = []
        self.f[chain.LIMITED] = 0.0
        self.f[chain.SHAPED] = 0.0
        self._filter.reset()


def run_ticks(
    channels: list[AxisChannel], held: np.ndarray, dp: np.ndarray, dv: np.ndarray,
    h: float, guard: np.ndarray, guarded: np.ndarray, acc: np.ndarray,
) -> None:  # fmt: skip
    """acc.shape[0] ticks of the channels (chain.run_chain): acc gets each tick's drive
    accelerations; held[c] is channel c's held direction (+1/0/-1, the drive's sign)."""
    cols = list(zip(*(ch.arrays() for ch in channels)))
    chain.run_chain(held, *(tuple(col) for col in cols), dp, dv, h, guard, guarded, acc)
