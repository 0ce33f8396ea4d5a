"""A crane behind OPC UA, in the place of the live runtime's simulator (`serve --plant`).

It offers the simulator's surface the runtime steps and reads (`dp`, `dv`,
`run_steps`, `step`, `status`, `pose()`, `y`, `tensions`, `drift`, `t`), so the pendant,
shapers, follow-hoisting, studies and identification run unchanged:

- the drive chain's accelerations are integrated into the commanded drive positions
  and speeds (`dp`, `dv`), exactly as the simulator integrates its kinematic drives,
  and `dv` leaves as the speed setpoints, bounded by the crane's limits, with the
  acceleration beside it (a drive ramps on through a late setpoint);
- what the scene, the plots and trials read (`pose()`, `y`, `tensions`) is the PLC's
  measured state: its trolley and bridge positions, cable lengths and angles (and, from
  a simulated PLC, the payload body itself);
- a link silent for LINK_TIMEOUT_S, or failed, makes `status` `link_lost: ...`, which
  the runtime latches as a fault (every axis stopped, the reason in /api/health); the
  setpoints go to zero.
"""

from __future__ import annotations

import numpy as np

from app.live.runtime import DRIVE_INDEX
from app.opcua.mapping import CHANNELS
from app.opcua.plc_link import PlcLink
from plant import CraneConfig, equilibrium
from plant.geometry import crane_pose, matrix_to_quat

# Streamed speeds integrate to a slightly different end than the commanded one (each is
# held for a link period): measured 0.6-2 mm on a 1.2 m step. At rest, a slow position
# trim closes that gap: 2 /s (a 0.5 s time constant, far from the 20 ms loop delay), at
# most 2 cm/s (no sway to speak of), nothing under 0.1 mm.
TRIM_GAIN = 2.0
TRIM_MAX = 0.02
TRIM_DEADBAND = 1e-4
# the trim waits this long once a drive is at rest on our side: the PLC still plays the
# stop's tail for a round trip and its playout delay (at most 0.2 s), and a trim keyed
# on that lag would push against a move not yet over
TRIM_SETTLE_S = 0.25
# the command leaves at least every 5 ms (the physics loop wakes for it): a shaped move's
# acceleration changes reach the drive this soon after they happen, not up to a 30 Hz
# snapshot period later. Each change's lateness is a sliver of acceleration the shaper
# did not plan, residual sway ~ da * lateness / omega, and only its spread from change to
# change counts (a constant delay shifts the whole move): with 33 ms batches the step's
# sway on a loaded machine was 0.7-1.1 mm against the simulation's 0.004 mm.
STREAM_S = 0.005


class ExternalPlant:
    """One configuration's view of the crane behind `link` (the link outlives it: a new
    configuration builds a new view on the same connection)."""

    stream_s = STREAM_S  # a real crane: on the wall clock (app.live.physics)

    def __init__(self, c: CraneConfig, link: PlcLink) -> None:
        self.config, self.link = c, link
        eq = equilibrium(c)
        self._body = eq.body
        self._rest_tensions = np.array(eq.tensions, float)
        lim = c.limits
        self._vmax = np.array([lim.max_velocity, lim.max_velocity, lim.max_velocity,
                               lim.max_velocity, lim.hoist_speed, lim.hoist_speed])  # fmt: skip
        m = link.measured()
        self.dp = (
            self._measured_dp()
            if m is not None
            else np.array(
                [eq.bridge_x, eq.bridge_x, *eq.trolley_y, c.cable_length_1, c.cable_length_2]
            )
        )
        self.dv = np.zeros(6)
        self._moving_until = np.full(6, -TRIM_SETTLE_S)  # self.t each drive last moved
        self.y = np.zeros(13)
        self.y[0:3], self.y[3:7] = eq.com, matrix_to_quat(eq.rotation)
        self.t = 0.0
        self.drift = 0.0  # a measured crane keeps its own constraints
        self.status = link.problem() or "ok"
        link.send(dict.fromkeys(CHANNELS, 0.0))

    def _measured_dp(self) -> np.ndarray:
        p = self.link.measured().positions
        return np.array([p["bridge"], p["bridge"], p["trolley_1"], p["trolley_2"],
                         p["hoist_1"], p["hoist_2"]], float)  # fmt: skip

    # -- stepping: the runtime's physics thread ------------------------------------------
    def run_steps(self, accels: np.ndarray, h: float) -> int:
        """Integrate the commanded drives over len(accels) steps and send the speeds;
        0 steps once the link is lost (status says why)."""
        if self.status != "ok":
            return 0
        why = self.link.problem()
        if why:
            self.status = why
            self.dv[:] = 0.0  # we command a stop; the PLC's watchdog stops it if we cannot
            self.link.send(dict.fromkeys(CHANNELS, 0.0))
            return 0
        a = np.asarray(accels, float)
        n = len(a)
        # the simulator's drive update (plant.kernel.rk4_step) summed over the batch:
        # x_n = x_0 + n h v_0 + h^2 sum_k (n - k - 1/2) a_k, v_n = v_0 + h sum_k a_k
        self.dp += n * h * self.dv + h * h * ((n - np.arange(n) - 0.5) @ a)
        self.dv += h * a.sum(axis=0)
        # a stop summed in one go leaves rounding (1e-18 m/s), not 0: at rest is at rest,
        # as the drive state reads it (the at-rest trim keys on it)
        self.dv[np.abs(self.dv) < 1e-12] = 0.0
        self.t += n * h
        self._moving_until[self.dv != 0.0] = self.t
        v = np.clip(self.dv, -self._vmax, self._vmax) + self._trim()
        last = a[-1] if len(a) else np.zeros(6)  # the ramp the drives are on now
        self.link.send({ch: float(v[i]) for ch, i in DRIVE_INDEX.items()},
                       {ch: float(last[i]) for ch, i in DRIVE_INDEX.items()})  # fmt: skip
        return len(a)

    def halt(self, why: str) -> None:
        """A fault latched on our side: no more batches come, so the drives are told to
        stop now (each at its own full deceleration), not left at their last speed."""
        self.dv[:] = 0.0
        self.link.send(dict.fromkeys(CHANNELS, 0.0))

    def _trim(self) -> np.ndarray:
        """The at-rest position trim per drive (m/s): toward the commanded position."""
        if self.link.measured() is None:
            return np.zeros(6)
        err = self.dp - self._measured_dp()
        settled = self.t - self._moving_until >= TRIM_SETTLE_S
        rest = (self.dv == 0.0) & settled & (np.abs(err) > TRIM_DEADBAND)
        return np.where(rest, np.clip(TRIM_GAIN * err, -TRIM_MAX, TRIM_MAX), 0.0)

    def step(self, accel: np.ndarray, h: float) -> str:
        self.run_steps(np.asarray(accel, float)[None, :], h)
        return self.status

    # -- what the crane measures -----------------------------------------------------------
    @property
    def tensions(self) -> np.ndarray:
        return self._rest_tensions.copy()  # no load cells mapped: the model's at rest

    def pose(self):  # noqa: ANN201 - plant.geometry.Pose
        """The measured crane: the payload body itself when the PLC gives it, else the
        hooks at the measured cable angles and lengths below the measured trolleys."""
        m = self.link.measured()
        c = self.config
        if m is None:
            return crane_pose(self.y[0:3], self.y[3:7], self.dp, self._body, c.suspension_height)
        dp = self._measured_dp()
        if m.cable_lengths is not None:
            dp[4:6] = m.cable_lengths
        if m.body_state is not None and len(m.body_state) == 13:
            self.y = np.array(m.body_state, float)
            return crane_pose(self.y[0:3], self.y[3:7], dp, self._body, c.suspension_height)
        return self._pose_from_angles(dp, m.angles)

    def _pose_from_angles(self, dp: np.ndarray, angles: dict[str, float]):  # noqa: ANN202
        """Hook i hangs L_i below trolley i at its measured (theta_i, phi_i); the body
        turns by the measured (beta, gamma, psi), zero where not measured."""
        z = self.config.suspension_height
        hooks = []
        for i in (0, 1):
            th = angles.get(f"theta_{i + 1}", 0.0)
            ph = angles.get(f"phi_{i + 1}", 0.0)
            down = dp[4 + i] / np.sqrt(1.0 + np.tan(th) ** 2 + np.tan(ph) ** 2)
            top = np.array([dp[i], dp[2 + i], z])
            hooks.append(top + np.array([down * np.tan(ph), down * np.tan(th), -down]))
        R = _rotation(angles.get("beta", 0.0), angles.get("gamma", 0.0), angles.get("psi", 0.0))
        com = 0.5 * (hooks[0] + hooks[1]) - R @ (0.5 * (self._body.hook_1 + self._body.hook_2))
        self.y[0:3], self.y[3:7] = com, matrix_to_quat(R)
        return crane_pose(com, self.y[3:7], dp, self._body, z)


def _rotation(beta: float, gamma: float, psi: float) -> np.ndarray:
    """R = Rz(gamma) Rx(beta) Ry(psi): the inverse of plant.geometry.payload_angles."""
    cb, sb, cg, sg, cp, sp = (np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma),
                              np.cos(psi), np.sin(psi))  # fmt: skip
    rz = np.array([[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cb, -sb], [0.0, sb, cb]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rz @ rx @ ry


class PlantBehindOpc:
    """The runtime's plant factory for `serve --plant`: every configuration (a new one, a
    trial's, a reset) gets a view on the one link. The first view, and one built after
    the link was lost (a reset), clear the PLC's latched stop; the latter reconnects
    first: that is what Reset means here."""

    def __init__(self, link: PlcLink) -> None:
        self.link = link
        self._taken_over = False

    def __call__(self, c: CraneConfig) -> ExternalPlant:
        if not self._taken_over:
            # the supervisor before us (our own last run, whose exit tripped the PLC's
            # watchdog) left its stop latched: taking over at rest, with zero setpoints,
            # we clear it, or nothing would move and nothing would say why
            self._taken_over = True
            self.link.reset_plc()
        elif not self.link.alive:
            try:
                self.link.connect()
                self.link.reset_plc()
            except ValueError:
                pass  # the view's status says the link is lost, and the runtime latches it
        return ExternalPlant(c, self.link)
