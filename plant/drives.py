"""Axis servos: follow a velocity command within acceleration, velocity and travel limits.

Each axis (bridge, trolley 1, trolley 2, hoist 1, hoist 2) is a kinematic drive: the
servo picks the acceleration held over the next step so the drive velocity reaches
the command as fast as the limits allow, and it brakes at full deceleration when
the remaining travel is only just enough to stop. The payload never pushes back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import CraneConfig


@dataclass
class AxisServo:
    """One drive: limits (m/s^2, m/s, m) and its present position and velocity."""

    max_accel: float
    max_velocity: float
    lower: float
    upper: float
    position: float = 0.0
    velocity: float = 0.0

    def accel_for(self, v_cmd: float, h: float) -> float:
        """Acceleration to hold over the next h seconds to follow v_cmd (m/s)."""
        return self.accel_at(v_cmd, h, self.position, self.velocity)

    def accel_at(self, v_cmd: float, h: float, x: float, v: float) -> float:
        """The same law for a drive at position x (m) and velocity v (m/s) kept elsewhere
        (the live crane's simulator owns its drive state)."""
        if not math.isfinite(v_cmd):
            raise ValueError("velocity command must be finite")
        a_max = self.max_accel
        v_cmd = max(-self.max_velocity, min(self.max_velocity, v_cmd))
        a = max(-a_max, min(a_max, (v_cmd - v) / h))
        # travel guard, predictive: if after this step the remaining room could not
        # absorb a full-deceleration stop (discrete: v^2/2a + v h), brake instead
        v1 = v + a * h
        x1 = x + v * h + 0.5 * a * h * h
        stop = v1 * v1 / (2 * a_max) + abs(v1) * h
        if (v1 > 0 and self.upper - x1 < stop) or (v1 < 0 and x1 - self.lower < stop):
            a = max(-a_max, min(a_max, -v / h))
        return a

    def advance(self, accel: float, h: float) -> None:
        """Integrate the drive exactly over one step at constant acceleration."""
        self.position += self.velocity * h + 0.5 * accel * h * h
        self.velocity += accel * h
        if abs(self.velocity) < 1e-12:
            self.velocity = 0.0


def crane_servos(c: CraneConfig, positions: np.ndarray) -> dict[str, AxisServo]:
    """Servos for bridge, trolley_1, trolley_2, hoist_1, hoist_2 at `positions` (AXES order)."""
    lim = c.limits
    bottom_clearance = 0.05  # m of payload above the floor at full cable
    max_cable = min(
        lim.cable_max,
        c.suspension_height - max(c.payload_width, c.payload_width_1) - bottom_clearance,
    )
    return {
        "bridge": AxisServo(lim.max_accel, lim.max_velocity, 0.0, lim.workspace_x, positions[0]),
        "trolley_1": AxisServo(lim.max_accel, lim.max_velocity, 0.0, lim.workspace_y, positions[2]),
        "trolley_2": AxisServo(lim.max_accel, lim.max_velocity, 0.0, lim.workspace_y, positions[3]),
        "hoist_1": AxisServo(
            lim.hoist_accel, lim.hoist_speed, lim.cable_min, max_cable, positions[4]
        ),
        "hoist_2": AxisServo(
            lim.hoist_accel, lim.hoist_speed, lim.cable_min, max_cable, positions[5]
        ),
    }


def velocity_profile_segments(
    servo: AxisServo, v_cmd: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Follow sampled commands v_cmd[k] (one per step of h s): (knots, accelerations)."""
    acc = np.empty(len(v_cmd))
    for k, v in enumerate(v_cmd):
        acc[k] = servo.accel_for(float(v), h)
        servo.advance(acc[k], h)
    return np.arange(len(v_cmd) + 1) * h, acc
