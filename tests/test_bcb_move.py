"""One BCB move on both sides of the plant/shapers boundary: the drive profile
(plant.bcb_steps, which the live channels sample) and the trapezoidal shaper
(shapers.trapezoid_shaper) have the same switch times, and the channel's velocity
samples cover the distance (the two packages may not import each other, so the
timing stands in each; this keeps them one move)."""

import numpy as np
import pytest

from app.live.channels import bcb_velocity
from plant import bcb_steps
from shapers import ImpulseSequence, trapezoid_shaper


@pytest.mark.parametrize("distance", [0.05, 0.1089, 0.2, 1.2, -1.2, 3.0])
def test_drive_profile_and_trapezoid_shaper_are_one_move(distance):
    a, v_max, h = 1.0, 0.33, 1e-3
    times, jumps = bcb_steps(distance, a, v_max)
    # a triangular move has two steps at the peak: the sequence merges them into one
    steps = ImpulseSequence.from_unsorted(times, jumps / (np.sign(distance) * a))
    assert steps == trapezoid_shaper(distance, a, v_max)
    v = np.asarray(bcb_velocity(distance, a, v_max, h))
    # piecewise-linear samples cover the distance; a switch between two samples cuts a
    # corner of at most a h^2 / 2 in area
    covered = np.trapezoid(np.concatenate([[0.0], v]), dx=h)
    assert covered == pytest.approx(distance, abs=a * h * h)
    assert v[-1] == 0.0 and np.max(np.abs(v)) <= v_max + 1e-12
