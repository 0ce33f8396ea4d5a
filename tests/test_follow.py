"""Issue 12: modes and shapers that follow hoisting; moves that hoist."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from app.live.runtime import Runtime
from plant import CraneConfig, ModeMap, axis_modes, modes, simulate_move
from plant.sim import energy
from shapers import ImpulseSequence, residual_vibration


def hoist(rt: Runtime, to: float) -> None:
    """Hold hoist-up until both cables are at most `to`, then let the crane settle."""
    rt.pendant.press("hoist", 1, source="test", hold_s=60)
    while rt.cable_lengths()[0] > to:
        rt.advance(0.05)
    rt.pendant.release(source="test")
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
    assert sh["spec"] == "mine" and not sh["follow"]
    assert sh["times"] == pytest.approx(custom.times) and sh["amplitudes"] == pytest.approx(
        custom.amplitudes
    )
    assert rt.shaper("trolley")["follow"]  # the other axis still follows
    rt.follow_shaper("bridge")  # until the user asks for follow again
    assert rt.shaper("bridge")["follow"] and rt.shaper("bridge")["spec"] != "mine"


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
    - the scheduled ZV meets the midpoint frequency, and what it leaves comes from the
      swing growing while the cable shortens between its two impulses (amplitude
      ~ L^-3/4, the adiabatic invariant E/w): at most (3/8) dL / L of the sway, dL the
      hoisting over the window."""
    from app.follow import follow_design, schedule
    from plant import cable_length_at

    c, hoist = CraneConfig(), (0.7, 0.7)

    def res(shaper) -> float:
        r = simulate_move(c, trolley=1.0, duration=30.0, hoist_to=hoist, trolley_shaper=shaper)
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


def test_the_scene_shows_a_ghost_where_the_crane_will_stop():
    import viser

    from app.viser.scene import CraneScene

    server = viser.ViserServer(port=0, verbose=False)
    try:
        rt = Runtime()
        scene = CraneScene(server, rt.config)
        rest_mark = np.array(rt.snapshot()["laser"][0])
        x0 = rt.drive("bridge").position
        rt.pendant.press("bridge", 1, source="test", hold_s=60)
        rt.advance(1.5)
        rt.pendant.release(source="test")
        rt.advance(0.3)  # coasting through the bridge shaper
        scene.update(rt.snapshot())
        ghost = np.array(scene.ghost_marks[0].position)
        assert scene.ghost_marks[0].visible and scene.ghost_outline.visible
        rt.advance(8.0)
        final = rt.drive("bridge").position
        # the ghost mark is the mark at rest, moved to where the bridge ended
        assert ghost[:2] == pytest.approx(rest_mark + [final - x0, 0.0], abs=1e-6)
        scene.update(rt.snapshot())
        assert not scene.ghost_marks[0].visible  # at rest: no ghost
    finally:
        server.stop()


def test_the_live_follow_shaper_is_length_scheduled_while_hoisting():
    """On the live crane: the trolley held for 3 s while both hoists run up from 1.5 m,
    then the hoists stop at 0.9 m. The same pendulum bounds as the offline test: the
    shaper fixed at the start is mismatched at the stop pulse as |cos(pi f / 2 f0)|
    predicts; the scheduled one leaves no more than the growth term (3/8) dL / L."""
    from scenarios import live_trolley_while_hoisting as trial

    from plant import cable_length_at

    unshaped, fixed, follow = (trial(k, grid=10) for k in ("unshaped", "fixed", "follow"))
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
