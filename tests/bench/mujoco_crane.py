"""The nominal crane rebuilt in MuJoCo, for a side-by-side benchmark only.

Both trolleys move together, so the bridge move is simulated in the trolleys'
frame: a time-varying gravity (-a_x(t), 0, -g) is exactly the fictitious force of
the accelerating frame. Cable 1 carries hook 1 at its end and holds the payload by
a ball joint; cable 2 (with hook 2) closes the loop with an equality `connect`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from plant import CraneConfig
from plant.body import plate_moments


def plate_inertia(c: CraneConfig) -> tuple[np.ndarray, np.ndarray]:
    """Plate centroid (payload frame: x normal, y along hooks, z up) and inertia there."""
    L, w1, w2, M = c.payload_length, c.payload_width_1, c.payload_width, c.payload_mass
    mo = plate_moments(L, w1, w2)
    pu, pw = mo["u"] / mo["A"], mo["w"] / mo["A"]
    rho = M / mo["A"]
    syy = rho * mo["uu"] - M * pu**2
    szz = rho * mo["ww"] - M * pw**2
    syz = -(rho * mo["uw"] - M * pu * pw)  # y = u - pu, z = -(w - pw)
    inertia = np.array([[syy + szz, 0, 0], [0, szz, -syz], [0, -syz, syy]])
    return np.array([0.0, pu, -pw]), inertia


def build(c: CraneConfig, timestep: float) -> tuple[mujoco.MjModel, mujoco.MjData]:
    com, inertia = plate_inertia(c)
    L1, L2, H = c.cable_length_1, c.cable_length_2, c.suspension_height
    y1 = c.start_y - c.trolley_separation / 2
    y2 = y1 + c.trolley_separation
    full = " ".join(f"{v:.12g}" for v in inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])
    tiny = "1e-6 1e-6 1e-6"
    # the bridge's acceleration a(t) acts as a world-x force -m a(t) on every body at its
    # centre of mass (three actuators, control = -a): the fictitious force of the frame
    xml = f"""
<mujoco>
  <option timestep="{timestep}" integrator="RK4" gravity="0 0 -{c.gravity}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <site name="world"/>
    <body name="cable1" pos="{c.start_x} {y1} {H}">
      <joint name="top1" type="ball" damping="0"/>
      <inertial pos="0 0 {-L1}" mass="{c.hook_mass_1}" diaginertia="{tiny}"/>
      <site name="com_cable1" pos="0 0 {-L1}"/>
      <body name="payload" pos="0 0 {-L1}">
        <joint name="hook1" type="ball" damping="0"/>
        <inertial pos="{com[0]} {com[1]} {com[2]}" mass="{c.payload_mass}"
                  fullinertia="{full}"/>
        <site name="hook1" pos="0 0 0"/>
        <site name="com_payload" pos="{com[0]} {com[1]} {com[2]}"/>
      </body>
    </body>
    <body name="cable2" pos="{c.start_x} {y2} {H}">
      <joint name="top2" type="ball" damping="0"/>
      <inertial pos="0 0 {-L2}" mass="{c.hook_mass_2}" diaginertia="{tiny}"/>
      <site name="hook2" pos="0 0 {-L2}"/>
    </body>
  </worldbody>
  <equality>
    <connect body1="cable2" body2="payload" anchor="0 0 {-L2}"
             solref="{2 * timestep} 1" solimp="0.9999 0.99999 0.001"/>
  </equality>
  <actuator>
    <general site="com_cable1" refsite="world" gear="{c.hook_mass_1} 0 0 0 0 0"
             ctrllimited="false"/>
    <general site="com_payload" refsite="world" gear="{c.payload_mass} 0 0 0 0 0"
             ctrllimited="false"/>
    <general site="hook2" refsite="world" gear="{c.hook_mass_2} 0 0 0 0 0"
             ctrllimited="false"/>
  </actuator>
  <sensor>
    <framepos objtype="site" objname="hook1"/>
    <framepos objtype="site" objname="hook2"/>
  </sensor>
</mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def step_accelerations(seg_t: np.ndarray, seg_ax: np.ndarray, timestep: float):
    """(t, bridge position, each step's mean acceleration) of the exact BCB kinematics."""
    n = int(round(seg_t[-1] / timestep))
    t = np.arange(n + 1) * timestep
    x = np.zeros(n + 1)
    v = xs = 0.0
    k = 0
    a_mean = np.zeros(n)
    for i in range(n):
        t0, t1 = t[i], t[i + 1]
        imp = 0.0
        tt = t0
        while tt < t1 - 1e-15:
            while k + 1 < seg_t.size - 1 and seg_t[k + 1] <= tt + 1e-15:
                k += 1
            te = min(t1, seg_t[k + 1])
            a = seg_ax[k]
            dt = te - tt
            xs += v * dt + 0.5 * a * dt * dt
            v += a * dt
            imp += a * dt
            tt = te
        a_mean[i] = imp / timestep
        x[i + 1] = xs
    return t, x, a_mean


def simulate_bridge_move(
    c: CraneConfig, seg_t: np.ndarray, seg_ax: np.ndarray, timestep: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, hook 1, hook 2 world positions) for bridge accelerations seg_ax on seg_t,
    stepped inside MuJoCo by mujoco.rollout (no Python per step)."""
    from mujoco import rollout

    model, data = build(c, timestep)
    t, x, a_mean = step_accelerations(seg_t, seg_ax, timestep)
    size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state0 = np.zeros(size)
    mujoco.mj_getState(model, data, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.repeat(-a_mean[:, None], 3, axis=1)[None]
    _, sensors = rollout.rollout(model, data, state0[None], control)
    # a step's sensors are evaluated at its start: row i is the state at t[i]
    sens = sensors[0]
    offset = np.column_stack([x[:-1], np.zeros(x.size - 1), np.zeros(x.size - 1)])
    return t[:-1], sens[:, 0:3] + offset, sens[:, 3:6] + offset
