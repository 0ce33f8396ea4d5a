"""Shaping that follows the crane: shapers designed from the modes it has now, and,
while it hoists, from the modes predicted along the hoisting plan (length scheduling).

A command step issued at time s is shaped by impulses at s + t_i. For one mode whose
frequency drifts as the cable shortens, the response to the impulse at s + t_i
cancels the one at s when their phase difference, the integral of w(t) over the
window between them, is what the shaper was designed for. To first order that is
the design evaluated at the window's midpoint: each mode's factor is designed at the
cable lengths the plan gives at s + T_j / 2, T_j that factor's own duration. Types
that are one design over all modes together (SI, SMA, UM-MV) are designed at the
modes predicted half their whole duration ahead.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from plant import CraneConfig, axis_modes, cable_length_at
from shapers import ImpulseSequence, TargetMode, shaper_type

FOLLOW = "follow"


def parse_follow(spec: str | None) -> str | None:
    """'follow' -> 'zv', 'follow:zvd' -> 'zvd'; None for any other spec."""
    if not spec:
        return None
    head, _, kind = spec.strip().partition(":")
    if head.lower() != FOLLOW:
        return None
    kind = (kind or "zv").strip().lower()
    shaper_type(kind)  # ValueError names the known types
    return kind


def at_lengths(c: CraneConfig, lengths: tuple[float, float]) -> CraneConfig:
    """The configuration with these cable lengths (clipped to the hoist range)."""
    lim = c.limits
    l1, l2 = (float(min(max(v, lim.cable_min), lim.cable_max)) for v in lengths)
    return c.replace(cable_length_1=l1, cable_length_2=l2)


def axis_targets(c: CraneConfig, axis: str, lengths: tuple[float, float]) -> list[TargetMode]:
    """The axis' modes at these cable lengths, as design targets."""
    at = at_lengths(c, lengths)
    return [TargetMode(m.frequency_hz, m.damping_ratio) for m in axis_modes(at, axis)]


def _per_mode(kind: str) -> bool:
    st = shaper_type(kind)
    return not (st.roles or st.bands or kind == "ummv")


def follow_design(
    c: CraneConfig, axis: str, kind: str = "zv", lengths: tuple[float, float] | None = None
) -> ImpulseSequence:
    """The axis shaper of this type at the modes the crane has at `lengths`."""
    lengths = lengths or (c.cable_length_1, c.cable_length_2)
    return shaper_type(kind).design(axis_targets(c, axis, lengths), {})


def schedule(
    c: CraneConfig,
    axis: str,
    hoist_to: tuple[float | None, float | None],
    kind: str = "zv",
) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
    """The length-scheduled shaper for a move while hoisting (plant.simulate_move's
    schedule): the impulse sequence for a command step issued at time s."""
    st = shaper_type(kind)
    n_modes = len(axis_targets(c, axis, (c.cable_length_1, c.cable_length_2)))

    def lengths(t: float) -> tuple[float, float]:
        return tuple(float(v) for v in cable_length_at(c, hoist_to, t))

    def factor(s: float, j: int) -> ImpulseSequence:
        """Mode j's factor for a step at s, designed at its window's midpoint."""
        half = 0.5 * st.design([axis_targets(c, axis, lengths(s))[j]], {}).duration
        return st.design([axis_targets(c, axis, lengths(s + half))[j]], {})

    def at(s: float) -> tuple[np.ndarray, np.ndarray]:
        if _per_mode(kind):
            seq = ImpulseSequence.impulse()
            for j in range(n_modes):  # each mode's factor at its own window's midpoint
                seq = seq.convolve(factor(s, j))
        else:
            half = 0.5 * st.design(axis_targets(c, axis, lengths(s)), {}).duration
            seq = st.design(axis_targets(c, axis, lengths(s + half)), {})
        return seq.times, seq.amplitudes

    return at
