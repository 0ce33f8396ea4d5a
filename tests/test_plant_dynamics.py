"""Dynamics: exact pendulum frequency, conservation, modal purity, damping, hoisting."""

import numpy as np
import pytest

from plant import energy, modes, nominal, run_segments, simulate_move
from plant.geometry import quat_to_matrix
from plant.modal import displaced_state, modal_basis, modal_coordinates

G = 9.81


def zero_crossing_freq(t, x):
    """Mean frequency from the interval between the first and last upward zero crossing."""
    s = np.sign(x - x.mean())
    idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    tc = t[idx] + (t[idx + 1] - t[idx]) * (-(x[idx] - x.mean()) / (x[idx + 1] - x[idx]))
    return (len(tc) - 1) / (tc[-1] - tc[0])


def test_trolley_mode_is_exact_pendulum():
    f_pend = np.sqrt(G / 1.5) / (2 * np.pi)  # parallelogram: the payload translates
    fs = [m.frequency_hz for m in modes(nominal())]
    assert min(abs(f - f_pend) / f_pend for f in fs) < 1e-4
    trolley = [m for m in modes(nominal()) if abs(m.theta[0]) > 0.5]
    assert len(trolley) == 1 and trolley[0].frequency_hz == pytest.approx(f_pend, rel=1e-4)


def test_bridge_modes_near_thesis():
    bridge = [m for m in modes(nominal()) if max(abs(m.phi[0]), abs(m.phi[1])) > 0.5]
    f = [m.frequency_hz for m in bridge]
    assert f == pytest.approx([0.38, 0.45, 0.79], abs=0.01)


def test_rectangle_bridge_move_excites_no_twist():
    c = nominal().replace(payload_shape="trapezoid", payload_width_1=1.2)
    res = simulate_move(c, bridge=1.2, duration=30)
    ang = res.trajectory.angles(c.suspension_height)
    assert np.abs(ang["gamma"]).max() < 1e-9
    assert np.abs(ang["phi_1"] - ang["phi_2"]).max() < 1e-9
    assert np.abs(ang["phi_1"]).max() > 0.05  # it does swing
    # the triangle, by contrast, twists
    tri = simulate_move(nominal(), bridge=1.2, duration=30).trajectory
    assert np.abs(tri.angles(3.2)["gamma"]).max() > 0.02


def test_linearization_matches_small_nonlinear_response_fft():
    c = nominal()
    # a small bridge jog excites the three bridge modes
    seg_t = np.array([0.0, 0.05, 0.1, 400.0])
    acc = np.zeros((3, 6))
    acc[0, :2], acc[1, :2] = 0.2, -0.2
    tr = run_segments(c, seg_t, acc, record_every=4)
    phi1 = tr.angles(c.suspension_height)["phi_1"]
    dt = tr.t[2] - tr.t[1]
    x = phi1[tr.t > 0.1]
    x = (x - x.mean()) * np.hanning(x.size)
    nfft = 2**22
    spec = np.abs(np.fft.rfft(x, nfft))
    f = np.fft.rfftfreq(nfft, dt)
    bridge = [m.frequency_hz for m in modes(c) if abs(m.phi[0]) + abs(m.phi[1]) > 0.1]
    for fm in bridge:
        band = (f > fm * 0.95) & (f < fm * 1.05)
        peak = f[band][np.argmax(spec[band])]
        assert peak == pytest.approx(fm, rel=2e-3)


@pytest.mark.parametrize("cables", [(1.5, 1.5), (1.2, 1.6)])
def test_single_mode_release_stays_in_its_mode_and_frequency(cables):
    c = nominal().replace(cable_length_1=cables[0], cable_length_2=cables[1])
    freqs, _ = modal_basis(c)
    for k in range(4):
        w = np.zeros(4)
        w[k] = 0.03
        tr = run_segments(
            c, np.array([0.0, 300.0]), np.zeros((1, 6)), state=displaced_state(c, w), record_every=4
        )
        assert tr.status == "ok"
        eta = modal_coordinates(c, tr.com, tr.quat)
        amp = np.abs(eta).max(axis=0)
        others = np.delete(amp, k)
        assert others.max() < 1e-2 * amp[k]  # no modal coupling
        assert zero_crossing_freq(tr.t, eta[:, k]) == pytest.approx(freqs[k], rel=2e-3)


def test_free_swing_300s_conserves_energy_and_constraints():
    c = nominal()
    w = np.array([0.4, 0.3, 0.4, 0.2])  # a large mixed swing, several degrees
    # 5 ms steps: RK4's energy error per step ~ (w h)^6, so this is the step the
    # 1e-6 drift budget over 300 s needs (the 10 ms default gives 1.5e-6)
    tr = run_segments(
        c, np.array([0.0, 300.0]), np.zeros((1, 6)), state=displaced_state(c, w), h_max=0.005
    )
    E = energy(c, tr)
    rest = energy(c, run_segments(c, np.array([0.0, 0.01]), np.zeros((1, 6))))[0]
    swing = E[0] - rest
    assert swing > 0.05  # J: a real swing, not rest
    assert np.ptp(E) / swing < 1e-6
    assert tr.constraint_drift_m < 1e-9
    ang = tr.angles(c.suspension_height)
    assert np.degrees(np.abs(ang["phi_2"]).max()) > 3  # large enough to be nonlinear


def test_damping_decays_and_ratios_positive():
    c = nominal().replace(damping=True)
    ms = modes(c)
    assert all(m.damping_ratio > 0 for m in ms)
    res = simulate_move(c, bridge=1.2, duration=60)
    hook = res.trajectory.hook_2[:, 0]
    t = res.trajectory.t
    early = np.ptp(hook[(t > res.command_end_s) & (t < res.command_end_s + 10)])
    late = np.ptp(hook[t > res.command_end_s + 50])
    assert late < 0.2 * early


def test_hoisting_tracks_pendulum_frequency():
    c = nominal()
    # swing in the trolley mode, then hoist both cables up at 0.1 m/s for 6 s
    w = np.zeros(4)
    f, vecs = modal_basis(c)
    k = int(np.argmin(np.abs(f - np.sqrt(G / 1.5) / (2 * np.pi))))
    w[k] = 0.2
    v = 0.1
    seg_t = np.array([0.0, 0.5, 6.5, 7.0])
    acc = np.zeros((3, 6))
    acc[0, 4:], acc[2, 4:] = -v / 0.5, v / 0.5  # ramp to -0.1 m/s, hold, ramp back
    tr = run_segments(c, seg_t, acc, state=displaced_state(c, w), h_max=0.002)
    assert tr.status == "ok"
    theta = tr.angles(c.suspension_height)["theta_1"]
    # half periods between zero crossings vs the pendulum at the mean cable length
    s = np.sign(theta)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    tc = tr.t[idx] - theta[idx] * (tr.t[idx + 1] - tr.t[idx]) / (theta[idx + 1] - theta[idx])
    L = tr.drive_pos[:, 4]
    for a, b in zip(tc[:-1], tc[1:]):
        Lm = np.interp(0.5 * (a + b), tr.t, L)
        assert 1 / (2 * (b - a)) == pytest.approx(np.sqrt(G / Lm) / (2 * np.pi), rel=0.01)
    assert L[-1] == pytest.approx(1.5 - v * 6.5, abs=1e-9)


def test_slack_cable_is_reported():
    c = nominal()
    # pay out cable 1 faster than free fall: it must go slack
    seg_t = np.array([0.0, 0.2, 2.0])
    acc = np.zeros((2, 6))
    acc[0, 4] = 15.0
    tr = run_segments(c, seg_t, acc)
    assert tr.status == "slack_cable"
    assert tr.t[-1] < 0.25


def test_nan_inputs_rejected():
    with pytest.raises(ValueError, match="finite"):
        run_segments(nominal(), np.array([0.0, 1.0]), np.array([[np.nan, 0, 0, 0, 0, 0]]))
    with pytest.raises(ValueError, match="finite"):
        simulate_move(nominal(), bridge=float("nan"))


def test_rotation_stays_orthonormal():
    tr = simulate_move(nominal(), bridge=1.2, trolley=0.5, duration=20).trajectory
    R = quat_to_matrix(tr.quat)
    err = np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3)).max()
    assert err < 1e-12


def test_step_amplitudes_trolley_closed_form_and_bridge_vs_simulation():
    from plant import step_amplitudes

    c = nominal()
    # a trolley pendulum under a step a swings about atan(a/g) by a/g (linear)
    tr_amp = step_amplitudes(c, "trolley", accel=1.0)
    k = int(np.argmax(tr_amp[:, 0]))
    assert tr_amp[k] == pytest.approx([1.0 / G, 1.0 / G], rel=1e-6)
    # bridge: a small 1/2 BCB (two steps, +a at 0 and -a at ta), fitted at the modal
    # frequencies; one step's amplitude = fitted amplitude / |1 - e^{i w ta}|
    a, ta = 0.02, 0.33
    seg_t = np.array([0.0, ta, ta + 60.0])
    acc = np.zeros((2, 6))
    acc[0, :2] = a
    tr = run_segments(c, seg_t, acc, record_every=2)
    sel = tr.t > ta
    t = tr.t[sel] - ta
    ang = tr.angles(c.suspension_height)
    freqs = [m.frequency_hz for m in modes(c)]
    A = np.column_stack(
        [np.ones_like(t)] + [f(2 * np.pi * fk * t) for fk in freqs for f in (np.cos, np.sin)]
    )
    model = step_amplitudes(c, "bridge", accel=a)
    for h, key in enumerate(("phi_1", "phi_2")):
        coef, *_ = np.linalg.lstsq(A, ang[key][sel], rcond=None)
        for k, fk in enumerate(freqs):
            fitted = np.hypot(coef[1 + 2 * k], coef[2 + 2 * k])
            if model[k, h] < 1e-3 * model[:, h].max():
                assert fitted < 1e-3 * model[:, h].max()  # not excited (the trolley mode)
                continue
            one_step = fitted / (2 * abs(np.sin(np.pi * fk * ta)))
            assert one_step == pytest.approx(model[k, h], rel=0.01)


def test_the_live_pose_and_batched_steps_agree_with_their_reference_forms():
    """Simulator.pose (compiled, one instant) gives crane_pose's numbers, and run_steps
    gives what the same accelerations give step by step, to the last bit; the hooks sit
    a cable length from their trolleys (the constraint, independent of either form)."""
    from plant.geometry import crane_pose
    from plant.sim import Simulator

    c = nominal().replace(payload_shape="trapezoid", payload_width_1=2.0, cable_length_1=1.2)
    acc = np.zeros((3000, 6))
    acc[:700, 0] = acc[:700, 1] = 0.4
    acc[200:900, 2:4] = 0.3
    acc[:500, 4] = -0.1
    one, batched = Simulator(c), Simulator(c)
    for row in acc:
        one.step(row, 1e-3)
    assert batched.run_steps(acc, 1e-3) == 3000
    for name in ("y", "dp", "dv", "lam"):
        assert np.array_equal(getattr(one, name), getattr(batched, name)), name
    assert one.t == batched.t and one.drift == batched.drift
    s = batched
    fast = s.pose()
    ref = crane_pose(s.y[0:3], s.y[3:7], s.dp, s.eq.body, c.suspension_height)
    for k in ("hooks", "tops", "ends"):
        assert np.allclose(np.array(getattr(fast, k)), np.array(getattr(ref, k)), atol=1e-14), k
    assert np.allclose(fast.R, ref.R, atol=1e-14)
    for k, v in ref.angles.items():
        assert float(fast.angles[k]) == pytest.approx(float(v), abs=1e-14), k
    assert abs(float(fast.angles["beta"])) > 0.01  # a pitched, swinging payload: a real check
    for hook, top, length in zip(fast.hooks, fast.tops, s.dp[4:6]):
        assert np.linalg.norm(hook - top) == pytest.approx(length, abs=1e-9)
