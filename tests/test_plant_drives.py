"""Axis servos and BCB moves against closed-form kinematics."""

import numpy as np
import pytest

from plant import bcb_steps, nominal, run_segments, simulate_move
from plant.drives import AxisServo, crane_servos, velocity_profile_segments


def test_servo_follows_step_within_limits():
    s = AxisServo(1.0, 0.33, 0.0, 10.0, position=2.0)
    h = 0.001
    v_cmd = np.full(3000, 0.5)  # above v_max: clipped
    knots, acc = velocity_profile_segments(s, v_cmd, h)
    assert np.abs(acc).max() <= 1.0 + 1e-12
    assert s.velocity == pytest.approx(0.33)
    # ramp 0.33 s at 1 m/s^2 (0.05445 m), then 2.67 s at 0.33 m/s
    assert s.position == pytest.approx(2.0 + 0.33**2 / 2 + 0.33 * (3.0 - 0.33), abs=1e-9)


def test_servo_stops_before_travel_limit():
    s = AxisServo(1.0, 0.33, 0.0, 10.0, position=9.0)
    h = 0.001
    for _ in range(10000):
        s.advance(s.accel_for(0.33, h), h)
    assert s.velocity == 0.0
    assert 10.0 - 0.33 * h * 3 <= s.position <= 10.0
    # and it still moves away from the limit
    a = s.accel_for(-0.33, h)
    assert a < 0


def test_servo_rejects_nan():
    with pytest.raises(ValueError):
        AxisServo(1.0, 0.33, 0.0, 10.0).accel_for(float("nan"), 0.01)


def test_plant_follows_servo_profile():
    c = nominal()
    servos = crane_servos(c, np.array([2.0, 2.0, 3.1, 5.4, 1.5, 1.5]))
    b = servos["bridge"]
    h = 0.01
    v_cmd = np.r_[np.full(300, 0.33), np.zeros(300)]
    knots, acc = velocity_profile_segments(b, v_cmd, h)
    seg = np.zeros((acc.size, 6))
    seg[:, 0] = seg[:, 1] = acc
    tr = run_segments(c, knots, seg)
    assert tr.drive_pos[-1, 0] == pytest.approx(b.position, abs=1e-12)
    assert tr.drive_vel[-1, 0] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(tr.drive_vel[:, 0]).max() <= 0.33 + 1e-12


@pytest.mark.parametrize("d", [0.05, 0.5, 1.2, -2.0])
def test_bcb_move_covers_distance(d):
    t, j = bcb_steps(d, 1.0, 0.33)
    res = simulate_move(nominal(), bridge=d, duration=5)
    tr = res.trajectory
    assert tr.drive_pos[-1, 0] - tr.drive_pos[0, 0] == pytest.approx(d, abs=1e-9)
    assert np.abs(tr.drive_vel[:, 0]).max() <= 0.33 + 1e-12
    # move time of a BCB: 2 t_a + t_c = d / v + v / a when v_max is reached
    if abs(d) >= 0.33**2:
        assert t[-1] == pytest.approx(abs(d) / 0.33 + 0.33, rel=1e-12)


def test_shaped_move_keeps_distance_and_takes_shaper_longer():
    zv = (np.array([0.0, 1 / (2 * 0.407)]), np.array([0.5, 0.5]))
    un = simulate_move(nominal(), trolley=1.0, duration=5)
    sh = simulate_move(nominal(), trolley=1.0, trolley_shaper=zv, duration=5)
    assert sh.trajectory.drive_pos[-1, 2] == pytest.approx(un.trajectory.drive_pos[-1, 2], abs=1e-9)
    assert sh.command_end_s == pytest.approx(un.command_end_s + 1 / (2 * 0.407), abs=1e-9)
