"""Issue 12: modes and shapers that follow hoisting; moves that hoist."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from app.live.runtime import Runtime
from plant import CraneConfig, ModeMap, axis_modes, modes, nominal, simulate_move
from plant.sim import energy
from shapers import ImpulseSequence, residual_vibration


def hoist(rt: Runtime, to: float) -> None:
    """Hold hoist-up until both cables are at most `to`, then let the crane settle."""
    rt.press("hoist", 1, source="test", hold_s=60)
    while rt.cable_lengths()[0] > to:
        rt.advance(0.05)
    rt.release(source="test")
    rt.advance(2.0)


def test_the_mode_map_matches_exact_analyses():
    c = CraneConfig()
    mm = ModeMap.build(c)
    rng = np.random.default_rng(7)
    for l1, l2 in [*rng.uniform(0.35, 2.55, (12, 2)), (0.8, 0.8), (2.2, 2.2)]:
        exact = [m.frequency_hz for m in modes(c.replace(cable_length_1=l1, cable_length_2=l2))]
        got = [m.frequency_hz for m in mm.at(l1, l2)]
        assert got == pytest.approx(exact, rel=0.006)
    node = float(mm.lengths[5])  # at a node the spline passes through the analysis
    exact = [m.frequency_hz for m in modes(c.replace(cable_length_1=node, cable_length_2=node))]
    assert [m.frequency_hz for m in mm.at(node, node)] == pytest.approx(exact, rel=1e-9)


def test_after_a_hoist_modes_and_follow_shapers_describe_the_crane_as_it_is():
    rt = Runtime()
    events = []
    rt.subscribe(events.append)
    before = rt.shaper("trolley")["times"]
    hoist(rt, 0.8)
    l1, l2 = rt.cable_lengths()
    now = rt.config.replace(cable_length_1=l1, cable_length_2=l2)
    assert [m.frequency_hz for m in rt.modes] == pytest.approx(
        [m.frequency_hz for m in modes(now)], rel=1e-9
    )
    assert any(e.kind == "modes" and e.exact for e in events)
    for axis in ("trolley", "bridge"):
        sh = rt.shaper(axis)
        assert sh["follow"]
        seq = ImpulseSequence(sh["times"], sh["amplitudes"])
        for m in axis_modes(now, axis):  # every mode of its axis, from its own analysis
            assert residual_vibration(seq, m.frequency_hz, m.damping_ratio) <= 0.02
    assert rt.shaper("trolley")["times"] != pytest.approx(before)


def test_a_custom_shaper_stays_fixed_through_hoisting():
    rt = Runtime()
    custom = ImpulseSequence([0.0, 0.6, 1.3], [0.3, 0.4, 0.3])
    rt.set_shaper("bridge", custom, "mine", True)
    hoist(rt, 1.1)
    sh = rt.shaper("bridge")
    assert sh["label"] == "mine" and not sh["follow"]
    assert sh["times"] == pytest.approx(custom.times) and sh["amplitudes"] == pytest.approx(
        custom.amplitudes
    )
    assert rt.shaper("trolley")["follow"]  # the other axis still follows
    rt.follow_shaper("bridge")  # until the user asks for follow again
    assert rt.shaper("bridge")["follow"] and rt.shaper("bridge")["label"] != "mine"


def test_follow_of_another_per_mode_type_over_rest(tmp_path):
    """PUT {"spec": "follow:zvd"}: a ZVD at every bridge mode (V = 0 and dV/df = 0 there:
    its sensitivity is flat at each mode), kept following through a hoist; a whole-
    design type cannot follow live and gets a 422 naming spec."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from app.api import create_app
    from app.infra.storage import Store

    rt = Runtime()
    with TestClient(create_app(rt, store=Store(tmp_path))) as client:
        r = client.put("/api/shapers/bridge", json={"spec": "follow:zvd"})
        assert r.status_code == 200, r.text
        assert r.json()["follow"] and r.json()["follow_type"] == "zvd"
        bad = client.put("/api/shapers/bridge", json={"spec": "follow:si"})
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == "spec"
        assert "per-mode" in bad.json()["detail"][0]["msg"]
        hoist(rt, 1.0)
        sh = client.get("/api/shapers/bridge").json()
    assert sh["follow_type"] == "zvd"
    seq = ImpulseSequence(sh["times"], sh["amplitudes"])
    ms = axis_modes(rt.current_config(), "bridge")
    assert seq.n == 3 ** len(ms)  # one three-impulse factor per mode
    for m in ms:
        f = m.frequency_hz
        assert residual_vibration(seq, f) < 1e-6
        # 2 % off the mode a ZVD factor leaves cos^2(pi/2 * 1.02) (undamped closed form),
        # the other factors at most 1: quadratic, where a ZV's |cos| is linear (0.031)
        assert residual_vibration(seq, 1.02 * f) <= 1.01 * np.cos(np.pi / 2 * 1.02) ** 2


def test_hoisting_at_rest_changes_the_energy_by_m_g_dh():
    c = CraneConfig()
    res = simulate_move(c, hoist_to=(1.0, 1.0), duration=3.0)
    e = energy(c, res.trajectory)
    mass = c.payload_mass + c.hook_mass_1 + c.hook_mass_2
    assert res.trajectory.drive_pos[-1, 4:6] == pytest.approx([1.0, 1.0], abs=1e-9)
    assert e[-1] - e[0] == pytest.approx(mass * c.gravity * (1.5 - 1.0), rel=1e-6)


def test_move_hoist_to_is_checked_and_runs_from_the_cli():
    base = [sys.executable, "-m", "app.cli", "move", "--bridge", "1.0", "--duration", "5"]
    ok = subprocess.run([*base, "--hoist-to", "1.0", "--bridge-shaper", "follow", "--json"],
                        capture_output=True, text=True)  # fmt: skip
    assert ok.returncode == 0 and '"status": "ok"' in ok.stdout
    bad = subprocess.run([*base, "--hoist-to", "5"], capture_output=True, text=True)
    assert bad.returncode == 2 and "hoist" in bad.stderr and len(bad.stderr.splitlines()) == 1


def test_follow_schedules_the_trolley_shaper_along_the_hoist():
    """A trolley move while hoisting 1.5 -> 0.7 m. Bounds from the pendulum itself:
    - a ZV fixed at the start frequency f0, met by a pulse whose window midpoint sees
      the frequency f, leaves |cos(pi f / 2 f0)| of that pulse's sway;
    - the scheduled ZV places its second impulse where the mode's phase has advanced
      by pi, weighted for the swing's adiabatic growth; what it leaves is bounded by
      the growth term alone, at most (3/8) dL / L of the sway (amplitude ~ L^-3/4, the
      adiabatic invariant E/w), dL the hoisting over the window."""
    from app.design.follow import follow_design, schedule
    from plant import cable_length_at

    c, hoist = CraneConfig(), (0.7, 0.7)

    def res(shaper) -> float:
        r = simulate_move(c, trolley=1.0, duration=30.0, hoist_to=hoist, trolley_shaper=shaper)
        moved = r.trajectory.drive_pos[-1, 2] - r.trajectory.drive_pos[0, 2]
        assert moved == pytest.approx(1.0, abs=1e-6)  # the commanded distance, exactly
        return r.residual_pp_m["hook1"]["total"]

    fixed = follow_design(c, "trolley")
    unshaped, fx, fo = (
        res(None),
        res((fixed.times, fixed.amplitudes)),
        res(schedule(c, "trolley", hoist)),
    )
    f0 = axis_modes(c, "trolley")[0].frequency_hz
    lim = c.limits
    ta = lim.max_velocity / lim.max_accel
    pulses = (0.0, 1.0 / lim.max_velocity)  # the BCB's accel and decel pulses start
    v_fixed, grow = [], []
    for s in pulses:
        l_mid = cable_length_at(c, hoist, s + ta / 2 + fixed.duration / 2)[0]
        at = c.replace(cable_length_1=l_mid, cable_length_2=l_mid)
        f = axis_modes(at, "trolley")[0].frequency_hz
        v_fixed.append(abs(np.cos(np.pi * f / (2 * f0))))
        tau = 1 / (2 * f)
        grow.append(3 / 8 * lim.hoist_speed * tau / l_mid)
    assert fx >= 0.5 * max(v_fixed) * unshaped  # the fixed ZV is mismatched, as predicted
    assert fo <= max(grow) * unshaped  # the scheduled one leaves only the growth term
    assert fo <= 0.25 * fx


def test_follow_shapes_a_bridge_move_while_hoisting_in_each_modes_phase():
    """A bridge move while hoisting 1.5 -> 0.7 m: three modes drift at once, over a
    shaper three seconds long. Bounds from the physics of slowly varying oscillators:
    - the convolved ZV fixed at the start frequencies f_k0, met by a pulse whose window
      midpoint sees the swing mode at f, leaves prod_k |cos(pi f / 2 f_k0)| of its sway
      (the closed form of an undamped convolved ZV), at the worse of the two pulses;
    - follow places every impulse in its mode's phase, with the adiabatic amplitude
      weights, so what is left is of the order of the non-adiabatic term, the largest
      |dw/dt| / w^2 of the modes along the hoist (the WKB error), of the unshaped sway."""
    from app.design.follow import follow_design, schedule
    from plant import cable_length_at

    c, plan = CraneConfig(), (0.7, 0.7)

    def res(shaper) -> float:
        r = simulate_move(c, bridge=1.2, duration=30.0, hoist_to=plan, bridge_shaper=shaper)
        moved = r.trajectory.drive_pos[-1, 0] - r.trajectory.drive_pos[0, 0]
        # each pulse's velocity change comes late by its sequence's first moment: the
        # schedule equalizes them, so the bridge travels exactly the commanded 1.2 m
        assert moved == pytest.approx(1.2, abs=1e-6)
        return max(r.residual_pp_m[h]["total"] for h in ("hook1", "hook2"))

    fixed = follow_design(c, "bridge")
    unshaped, fx, fo = (
        res(None),
        res((fixed.times, fixed.amplitudes)),
        res(schedule(c, "bridge", plan)),
    )
    f0 = [m.frequency_hz for m in axis_modes(c, "bridge")]
    lim = c.limits
    ta = lim.max_velocity / lim.max_accel

    def bridge_hz(t: float) -> np.ndarray:
        l1, l2 = cable_length_at(c, plan, t)
        at = c.replace(cable_length_1=l1, cable_length_2=l2)
        return np.array([m.frequency_hz for m in axis_modes(at, "bridge")])

    v_fixed = []
    for s in (0.0, 1.2 / lim.max_velocity):  # the BCB's accel and decel pulses start
        f = bridge_hz(s + ta / 2 + fixed.duration / 2)[0]  # the swing mode, most of the sway
        v_fixed.append(np.prod([abs(np.cos(np.pi * f / (2 * fk))) for fk in f0]))
    eps = 0.0
    for t in np.arange(0.0, 8.0, 0.5):  # the hoist lasts 8 s at 0.1 m/s
        w0, w1 = 2 * np.pi * bridge_hz(t), 2 * np.pi * bridge_hz(t + 0.1)
        eps = max(eps, float(np.max(np.abs(w1 - w0) / 0.1 / w0**2)))
    assert fx >= 0.5 * max(v_fixed) * unshaped  # the fixed shaper is mismatched, as predicted
    assert fo <= eps * unshaped  # follow leaves only the non-adiabatic term
    assert fx > eps * unshaped  # which the fixed shaper does not reach
    assert fo <= 0.25 * fx


def test_the_scene_shows_a_ghost_where_the_crane_will_stop():
    import viser

    from app.viser.scene import CraneScene

    server = viser.ViserServer(port=0, verbose=False)
    try:
        rt = Runtime()
        scene = CraneScene(server, rt.config)
        rest_mark = np.array(rt.snapshot()["laser"][0])
        x0 = rt.drive("bridge").position
        rt.press("bridge", 1, source="test", hold_s=60)
        rt.advance(1.5)
        rt.release(source="test")
        rt.advance(0.3)  # coasting through the bridge shaper
        scene.update(rt.snapshot())
        assert scene.ghost_marks() is not None and scene.ghost_outline.visible
        ghost = scene.ghost_marks()[0]
        rt.advance(8.0)
        final = rt.drive("bridge").position
        # the ghost mark is the mark at rest, moved to where the bridge ended
        assert ghost[:2] == pytest.approx(rest_mark + [final - x0, 0.0], abs=1e-6)
        scene.update(rt.snapshot())
        assert scene.ghost_marks() is None and not scene.ghost_outline.visible  # at rest
    finally:
        server.stop()


def test_the_live_follow_shaper_is_length_scheduled_while_hoisting():
    """On the live crane: the trolley held for 3 s while both hoists run up from 1.5 m,
    then the hoists stop at 0.9 m. The same pendulum bounds as the offline test: the
    shaper fixed at the start is mismatched at the stop pulse as |cos(pi f / 2 f0)|
    predicts; the scheduled one leaves no more than the growth term (3/8) dL / L."""
    from scenarios import live_axis_while_hoisting as trial

    from plant import cable_length_at

    unshaped, fixed, follow = (trial("trolley", k, grid=10)
                               for k in ("unshaped", "fixed", "follow"))  # fmt: skip
    c = CraneConfig()
    lim = c.limits
    f0 = axis_modes(c, "trolley")[0].frequency_hz
    t_mid = 3.0 + 0.5 * lim.max_velocity / lim.max_accel + 0.25 / f0  # the stop pulse
    l_mid = cable_length_at(c, (0.9, 0.9), t_mid)[0]
    at = c.replace(cable_length_1=l_mid, cable_length_2=l_mid)
    f = axis_modes(at, "trolley")[0].frequency_hz
    assert fixed >= 0.5 * abs(np.cos(np.pi * f / (2 * f0))) * unshaped
    assert follow <= 3 / 8 * lim.hoist_speed / (2 * f) / l_mid * unshaped
    assert follow <= 0.25 * fixed


def test_the_live_bridge_follows_each_modes_phase_while_hoisting():
    """On the live crane: the bridge held for 3 s while both hoists run up from 1.5 m to
    0.9 m. Three modes drift under a three-second shaper; the live taps walk back along
    the recorded frequencies. The same physics as the offline bridge test: what follow
    leaves is of the order of the non-adiabatic term max |dw/dt| / w^2 of the bridge
    modes along the hoist, of the unshaped swing; the fixed shaper leaves more."""
    from scenarios import live_axis_while_hoisting as trial

    unshaped, fixed, follow = (trial("bridge", k, grid=10)
                               for k in ("unshaped", "fixed", "follow"))  # fmt: skip
    c = CraneConfig()
    eps = 0.0
    for length in np.arange(0.9, 1.5, 0.05):  # hoisting at hoist_speed, dL/dt known
        hz = [
            np.array(
                [
                    m.frequency_hz
                    for m in axis_modes(c.replace(cable_length_1=x, cable_length_2=x), "bridge")
                ]
            )
            for x in (length, length + 0.01)
        ]
        w0, w1 = 2 * np.pi * hz[0], 2 * np.pi * hz[1]
        dw_dt = np.abs(w1 - w0) / 0.01 * c.limits.hoist_speed
        eps = max(eps, float(np.max(dw_dt / w0**2)))
    assert follow <= eps * unshaped
    assert fixed > eps * unshaped
    assert follow <= 0.25 * fixed


@pytest.mark.parametrize("direction", [1, -1])  # hoisting up, then lowering
def test_a_live_fixed_step_while_hoisting_travels_the_commanded_distance(direction):
    """A 1.2 m fixed-step bridge move pushed while both hoists run. A velocity change
    leaves a shaper late by the taps' first moment sum(A_k D_k) (1/4 f per ZV factor),
    so scheduled taps, whose moment drifts with the modes, would make the bridge travel
    a different distance: 4 % here, the change of sum 1/4 f over the move. The runtime
    holds the moment fixed, to first order (an input's moment is predicted from the
    recent trend): within 2 %."""
    rt = Runtime(build_mode_map=lambda c: ModeMap.build(c, 10))
    assert rt.wait_for_mode_map(60)
    x0 = rt.drive("bridge").position
    # fixed steps on both: the hoists 0.6 m up (6.2 s) or 0.44 m down to the lowest the
    # plate clears the floor (4.6 s), started 0.3 s before the bridge's
    rt.set_pendant_mode("step")
    rt.set_steps(step_x=1.2, step_z=0.6 if direction > 0 else 0.44)
    assert rt.step("hoist", direction, source="test")
    for _ in range(10):
        rt.advance(0.03)
    assert rt.step("bridge", 1, source="test")
    for _ in range(170):  # 5 s: the move and its shaper, hoisting all along
        rt.advance(0.03)
    rt.release(source="test")
    for _ in range(300):
        rt.advance(0.03)
    assert rt.axis_idle("bridge")
    assert rt.drive("bridge").position - x0 == pytest.approx(1.2, rel=0.02)


def test_cranes_of_one_configuration_share_one_mode_map():
    """`serve --cranes N` builds a configuration's map once (app.live.mode_follow
    SharedMaps): the start position and cable lengths are not part of it, any other
    field is; the oldest of more than KEPT configurations is built again."""
    from app.live.mode_follow import SharedMaps

    built = []
    maps = SharedMaps(lambda c: built.append(c) or object())
    c = nominal()
    first = maps(c)
    assert maps(c.replace(start_x=3.0, cable_length_1=1.2)) is first and len(built) == 1
    assert maps(c.replace(payload_mass=c.payload_mass + 1.0)) is not first and len(built) == 2
    for k in range(SharedMaps.KEPT):
        maps(c.replace(payload_mass=c.payload_mass + 2.0 + k))
    maps(c)
    assert len(built) == 3 + SharedMaps.KEPT  # c was dropped as the oldest, built again
