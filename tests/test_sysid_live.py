"""Identification run live on the crane: through the runtime's pendant, drives and
shapers (headless here: the run advances the runtime itself), and over REST."""

import math
import threading
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from wall_clock import clock_pairs

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import CHANNELS, ConflictError, Runtime
from app.sysid.camera import Camera
from app.sysid.live import (
    IdentificationAbortedError,
    LiveIdentification,
    LiveSettings,
    cancelled_hz,
)
from plant import axis_modes
from shapers import residual_vibration


def drive_positions(rt) -> np.ndarray:
    return np.array([rt.drive(ch).position for ch in CHANNELS])


def nearest_error(found_hz, ref_hz):
    return min(abs(f - ref_hz) / ref_hz for f in found_hz)


def test_bridge_run_recovers_modal_frequencies_and_puts_everything_back():
    rt = Runtime()
    before = rt.shaper("bridge")
    rt.set_shaper("bridge", None, None, False)  # the operator had shaping off
    x0 = rt.drive("bridge").position
    run = LiveIdentification(rt, LiveSettings(axis="bridge", record_s=30.0))
    ident = run.run()
    found = [m["frequency_hz"] for m in ident.modes]
    ref = axis_modes(rt.config, "bridge")
    assert len(ref) == 3
    for m in ref:
        assert nearest_error(found, m.frequency_hz) < 0.01
    # shapes from the first (unshaped) record vs the modal analysis' phi_2 : phi_1
    for m in ref:
        got = min(ident.modes, key=lambda g: abs(g["frequency_hz"] - m.frequency_hz))
        assert got["shape"][1] == pytest.approx(m.phi[1] / m.phi[0], rel=0.05)
    assert len(ident.iterations) >= 2 and ident.iterations[-1]["new_hz"] == []
    assert ident.iterations[1]["shaper"] is not None  # the second run was shaped
    # every run really moved the crane: moves alternate, so it ends where it began
    assert len(run.records) == len(ident.iterations)
    assert rt.drive("bridge").position == pytest.approx(x0, abs=0.05)
    after = rt.shaper("bridge")
    assert after["label"] == before["label"] and after["enabled"] is False
    assert after["times"] == pytest.approx(before["times"])
    assert "sysid" not in rt.pendant_state().sources
    # the axis was following the crane's modes, and follows them again: a hoist retunes it
    assert before["follow"] and after["follow"] and after["follow_type"] == "zv"
    rt.press("hoist", 1, source="test", hold_s=60)
    rt.advance(3.0)
    rt.release(source="test")
    rt.advance(2.0)
    f_now = [m.frequency_hz for m in axis_modes(rt.current_config(), "bridge")]
    retuned = rt.shaper_sequence("bridge")
    assert min(f_now) > 1.02 * min(m.frequency_hz for m in ref)  # the cables are shorter
    assert max(residual_vibration(retuned, f) for f in f_now) < 0.02


def test_trolley_run_finds_the_pendulum_frequency():
    rt = Runtime()
    run = LiveIdentification(rt, LiveSettings(axis="trolley", record_s=25.0, max_iterations=2))
    ident = run.run()
    L = rt.config.cable_length_1
    f_pendulum = math.sqrt(rt.config.gravity / L) / (2 * math.pi)  # hooks swing as one pendulum
    assert nearest_error([m["frequency_hz"] for m in ident.modes], f_pendulum) < 0.01


def test_noisy_camera_with_dropouts_still_within_one_percent():
    rt = Runtime()
    cam = Camera(snr_db=20, dropouts=15, seed=3)
    ident = LiveIdentification(rt, LiveSettings(record_s=40.0, camera=cam)).run()
    found = [m["frequency_hz"] for m in ident.modes]
    for m in axis_modes(rt.config, "bridge"):
        assert nearest_error(found, m.frequency_hz) < 0.01


def test_operator_press_aborts_releases_and_restores():
    rt = Runtime()
    spec = rt.shaper("bridge")["label"]
    pressed = []

    def take_over(run):
        if run.state == "recording" and not pressed:
            pressed.append(rt.press("trolley", 1, source="rest"))

    run = LiveIdentification(rt, LiveSettings(record_s=20.0), on_change=take_over)
    with pytest.raises(IdentificationAbortedError, match="operator took over"):
        run.run()
    assert run.state == "aborted"
    assert rt.shaper("bridge")["label"] == spec
    assert "sysid" not in rt.pendant_state().sources
    assert rt.axis_idle("bridge")


def test_operator_driving_the_same_axis_gets_the_shaper_back_when_it_stops():
    rt = Runtime()
    spec = rt.shaper("bridge")["label"]
    pressed = []

    def take_over(rt):  # physics thread: grab the bridge once it is under way
        if not pressed and rt.drive("bridge").velocity > 0.2:
            pressed.append(rt.press("bridge", 1, source="rest"))

    rt.add_observer(take_over)
    run = LiveIdentification(rt, LiveSettings(record_s=20.0))
    with pytest.raises(IdentificationAbortedError, match="operator took over"):
        run.run()
    rt.advance(1.0)
    assert not rt.axis_idle("bridge")  # the operator still holds the bridge
    assert rt.shaper("bridge")["label"].startswith("sysid")  # cannot change while moving
    rt.release(source="rest")
    rt.advance(6.0)
    assert rt.axis_idle("bridge")
    assert rt.shaper("bridge")["label"] == spec  # put back as soon as it stopped


@pytest.mark.parametrize("action", ["reset", "config"])
def test_reset_or_new_configuration_mid_run_aborts(action):
    rt = Runtime()
    done = []

    def interfere(run):
        if run.state == "recording" and not done:
            done.append(1)
            if action == "reset":
                rt.reset()
            else:
                rt.set_config(rt.config.replace(payload_mass=20.0))  # at rest: allowed

    run = LiveIdentification(rt, LiveSettings(record_s=20.0), on_change=interfere)
    with pytest.raises(IdentificationAbortedError, match="reset|configuration"):
        run.run()
    assert run.records == []  # nothing measured on a crane that changed under it
    assert not rt.shaper("bridge")["label"].startswith("sysid")  # its own shaper is back


def test_refuses_a_moving_or_stopped_crane_and_bad_settings():
    rt = Runtime()
    rt.press("bridge", 1, source="test", hold_s=60)
    rt.advance(0.5)
    with pytest.raises(ConflictError, match="at rest"):
        LiveIdentification(rt, LiveSettings()).start()
    rt.release(source="test")
    rt.advance(6.0)  # stop through the bridge shaper (about 3 s long)
    assert rt.at_rest()
    rt.emergency_stop()
    with pytest.raises(ConflictError, match="e-stop"):
        LiveIdentification(rt, LiveSettings()).start()
    rt.reset_estop()
    for bad, field in [
        ({"axis": "hoist"}, "axis"),
        ({"distance_m": 20.0}, "distance_m"),
        ({"record_s": 1.0}, "record_s"),
        ({"speed": 100.0}, "speed"),
        ({"estimator": "prony"}, "estimator"),
    ]:
        with pytest.raises(ValueError, match=field):
            LiveSettings(**bad)
    # the move must fit the travel: 7.9 m from x = 2 m of a 10 m runway does not
    with pytest.raises(ValueError, match="does not fit"):
        LiveIdentification(rt, LiveSettings(distance_m=7.9)).start()


def test_steady_puts_the_load_at_equilibrium_in_place():
    rt = Runtime()
    rt.set_shaper("bridge", None, None, False)
    rt.press("bridge", 1, source="test", hold_s=60)
    rt.advance(2.0)
    rt.release(source="test")
    swing = []
    for _ in range(30):
        rt.advance(0.1)
        swing.append(abs(rt.hook_angles()[0]))
    assert rt.at_rest() and max(swing) > math.radians(1.0)  # it swings after the move
    dp = drive_positions(rt)
    rt.steady()
    assert np.allclose(drive_positions(rt), dp)
    a0 = np.array(rt.hook_angles())
    rt.advance(5.0)
    # at rest means at equilibrium: nothing moves in the next 5 s
    assert np.allclose(rt.hook_angles(), a0, atol=1e-7)
    assert np.allclose(drive_positions(rt), dp)


def test_listed_cancelled_frequency_really_leaves_no_residual():
    # a trolley pendulum tuned to the 2nd frequency a 2 m move is said to cancel:
    # the simulated move leaves (almost) no swing, a 1.5 m move leaves plenty
    from plant import nominal, simulate_move

    c0 = nominal()
    f = cancelled_hz(2.0, c0.limits.max_velocity)[1]
    L = c0.gravity / (2 * math.pi * f) ** 2  # pendulum length with that frequency
    c = c0.replace(cable_length_1=L, cable_length_2=L)
    hook = lambda d: simulate_move(c, trolley=d, duration=30).residual_pp_m["hook1"]["total"]  # noqa: E731
    assert hook(2.0) < 1e-2 * hook(1.5)  # 1.8e-3 measured: the swing is not quite linear


def test_time_scale_runs_the_clock_faster():
    rt = Runtime()
    with pytest.raises(ValueError, match="time_scale"):
        rt.set_time_scale(100)
    rt.set_time_scale(4.0)
    rt.start()
    try:
        clock_pairs(rt, 1.0)  # past start-up
        sim, wall = clock_pairs(rt, 6.0)
        ratio = sim / wall
    finally:
        rt.stop()
    assert 2.5 < ratio < 4.5  # 4 simulated s per wall s (loose: a shared CI machine)


@pytest.fixture
def client(tmp_path):
    rt = Runtime()
    with TestClient(create_app(rt, store=Store(tmp_path))) as c:
        c.rt = rt
        yield c


def test_rest_run_reports_modes_and_rejects_bad_fields(client):
    for body, field in [
        ({"axis": "hoist"}, "axis"),
        ({"record_s": 5}, "record_s"),
        ({"snr_db": 20, "noise_peak_deg": 4}, "noise_peak_deg"),
        ({"distance_m": 7.9}, "distance_m"),
    ]:
        r = client.post("/api/sysid/run", json=body)
        assert r.status_code == 422, r.text
        assert r.json()["detail"][0]["loc"][-1] == field
    idle = client.get("/api/sysid/run").json()
    assert idle["state"] == "idle" and idle["modes"] == [] and idle["iterations"] == []
    r = client.post("/api/sysid/run/apply")  # nothing identified yet
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "run"
    r = client.post("/api/sysid/run", json={"record_s": 20, "max_iterations": 1})
    assert r.status_code == 202
    assert client.post("/api/sysid/run", json={}).status_code == 409  # one run at a time
    finished = threading.Event()  # the run says when it ends (IdentificationChanged)
    ended = ("done", "aborted", "failed")
    client.rt.subscribe(lambda ev: ev.kind == "sysid" and ev.state in ended and finished.set())
    if client.get("/api/sysid/run").json()["state"] not in ended:
        assert finished.wait(60), "the identification run did not end within 60 s"
    st = client.get("/api/sysid/run").json()
    assert st["state"] == "done", st["message"]
    assert len(st["iterations"]) == 1
    found = [m["frequency_hz"] for m in st["modes"]]
    (swing, *_rest) = axis_modes(client.rt.config, "bridge")
    assert nearest_error(found, swing.frequency_hz) < 0.01
    # the Identify tab's "use identified modes", over REST: zero vibration at each mode
    sh = client.post("/api/sysid/run/apply").json()
    assert sh["axis"] == "bridge" and client.get("/api/shapers/bridge").json() == sh
    t, a = np.asarray(sh["times"]), np.asarray(sh["amplitudes"])
    for m in st["modes"]:
        z, w = max(0.0, m["damping_ratio"] or 0.0), 2 * np.pi * m["frequency_hz"]
        e = np.exp(z * w * (t - t[-1]) + 1j * w * np.sqrt(1 - z * z) * t)
        assert abs(np.sum(a * e)) < 1e-9


def test_live_amplitudes_match_the_linear_step_response():
    # at 5 % of the thesis acceleration (same t_a) the crane is linear: the SMA runs made
    # through the live channel, divided by the executed motion's total shaper factor,
    # must give the linear model's swing per acceleration step
    from plant import modes, nominal, step_amplitudes

    c = nominal().replace(max_accel=0.05, max_velocity=0.0165)
    rt = Runtime(c)
    run = LiveIdentification(rt, LiveSettings(record_s=30.0, distance_m=0.3, amplitudes=True))
    ident = run.run()
    assert len(run.records) == len(ident.iterations) + len(ident.modes)
    model = np.degrees(step_amplitudes(c, "bridge"))
    freqs = [m.frequency_hz for m in modes(c)]
    for m in ident.modes:
        k = int(np.argmin([abs(f - m["frequency_hz"]) for f in freqs]))
        np.testing.assert_allclose(m["per_impulse_deg"], model[k], rtol=0.01)
