"""The live runtime stepped by hand (no thread): pendant -> shaper -> drives -> plant."""

import numpy as np
import pytest
from wall_clock import HandClock, clock_pairs

from app.live.runtime import ConflictError, Runtime

A, V = 1.0, 0.33  # thesis Table 1.1 limits


def run(rt: Runtime, seconds: float, every: float = 0.01) -> list[dict]:
    """Advance and sample the snapshot every `every` s."""
    out = []
    for _ in range(int(round(seconds / every))):
        rt.advance(every)
        out.append(rt.snapshot())
    return out


def test_held_button_runs_bridge_at_commanded_velocity_within_limits():
    rt = Runtime(clock=HandClock())
    rt.set_shaper("bridge", None, None, enabled=False)
    x0 = rt.snapshot().axes["bridge"].position
    rt.press("bridge", +1, source="test", hold_s=60)
    snaps = run(rt, 4.0)
    v = np.array([s.axes["bridge"].velocity for s in snaps])
    t = np.array([s["time"] for s in snaps])
    assert v.max() == pytest.approx(V, abs=1e-12)
    assert np.all(np.abs(np.diff(v) / np.diff(t)) <= A + 1e-9)
    # unshaped trapezoid: ramp V/A at A, then cruise
    expect = V**2 / (2 * A) + V * (t[-1] - V / A)
    assert snaps[-1].axes["bridge"].position - x0 == pytest.approx(expect, abs=1e-6)


def test_release_and_lost_connection_stop():
    rt = Runtime(clock=HandClock())
    rt.press("bridge", +1, source="ws:7")
    run(rt, 4.0)
    assert rt.snapshot().axes["bridge"].velocity > 0.3
    rt.disconnect("ws:7")  # the page went away
    run(rt, 6.0)
    assert rt.snapshot().axes["bridge"].velocity == 0.0
    assert rt.pendant_log()[-1].action == "deadman"
    rt.press("trolley", -1, unit=1, source="rest")
    run(rt, 2.0)
    assert rt.snapshot().axes["trolley_1"].velocity < -0.1
    assert rt.snapshot().axes["trolley_2"].velocity == 0.0
    rt.release("trolley", 1)
    run(rt, 4.0)
    assert rt.snapshot().axes["trolley_1"].velocity == 0.0


def test_viser_tick_gap_is_a_release():
    now = [1000.0]
    rt = Runtime(clock=lambda: now[0])  # the wall clock, moved by hand (leases)
    rt.tick("bridge", +1, "both", "viser:1")
    run(rt, 0.1)
    now[0] += 0.29  # a tick gap shorter than the 0.3 s dead-man gap holds on
    run(rt, 0.01)
    assert rt.pendant_state().held == ("bridge+1",)
    now[0] += 0.02  # past it: released
    run(rt, 0.01)
    assert rt.pendant_state().held == ()
    assert rt.pendant_log()[-1].detail == "tick gap"


def test_estop_stops_all_axes_within_decel_limit_and_latches():
    rt = Runtime(clock=HandClock())
    rt.press("bridge", +1, source="test", hold_s=60)
    rt.press("trolley", +1, source="test", hold_s=60)
    run(rt, 5.0)
    v0 = rt.snapshot().axes["bridge"].velocity
    assert v0 == pytest.approx(V)
    rt.emergency_stop("test")
    snaps = run(rt, 1.0, every=0.001)
    vb = np.array([s.axes["bridge"].velocity for s in snaps])
    vt = np.array([s.axes["trolley_1"].velocity for s in snaps])
    stop_time = (np.argmax(vb == 0.0) + 1) * 0.001
    # straight deceleration, no shaper delay: V / A
    assert stop_time == pytest.approx(V / A, abs=0.003)
    assert np.all(np.abs(np.diff(vb)) <= A * 0.001 + 1e-12)
    assert vt[-1] == 0.0
    assert rt.press("bridge", +1, source="test", hold_s=60) is False  # latched
    run(rt, 1.0)
    assert rt.snapshot().axes["bridge"].velocity == 0.0
    rt.reset_estop("test")
    assert rt.press("bridge", +1, source="test", hold_s=60) is True
    run(rt, 1.0)
    assert rt.snapshot().axes["bridge"].velocity > 0


def test_fixed_step_push_moves_exactly_lx():
    rt = Runtime(clock=HandClock())
    rt.set_pendant_mode("step")
    rt.set_steps(step_x=1.3)
    x0 = rt.snapshot().axes["bridge"].position
    rt.press("bridge", +1, source="test", hold_s=60)  # a push in step mode
    run(rt, 12.0, every=0.1)
    assert rt.at_rest()
    assert rt.snapshot().axes["bridge"].position - x0 == pytest.approx(1.3, abs=1e-6)
    rt.step("trolley", -1, source="test")
    y0 = rt.snapshot().axes["trolley_1"].position
    run(rt, 10.0, every=0.1)
    assert rt.snapshot().axes["trolley_1"].position - y0 == pytest.approx(-0.6, abs=1e-6)


def residual_sway(shaped: bool) -> float:
    rt = Runtime(clock=HandClock())
    rt.set_shaper("bridge", None, None, enabled=shaped)
    rt.press("bridge", +1, source="test", hold_s=60)
    run(rt, 3.0, every=0.05)
    rt.release()
    run(rt, 5.0, every=0.05)  # the shaped stop finishes inside this
    assert rt.at_rest()
    tail = run(rt, 15.0, every=0.02)
    return max(max(abs(s["angles_deg"]["phi_1"]), abs(s["angles_deg"]["phi_2"])) for s in tail)


def test_shaped_jog_leaves_less_sway():
    un, sh = residual_sway(False), residual_sway(True)
    assert un > 1.0  # degrees: a real sway
    assert sh < 0.05 * un


def test_fault_stops_and_is_reported_not_raised():
    rt = Runtime(clock=HandClock())
    rt.press("bridge", +1, source="test", hold_s=60)
    run(rt, 1.0)
    rt._sim.y[7] = np.nan  # fault injection: only a test poisons the plant from outside
    run(rt, 0.5)
    snap = rt.snapshot()
    assert snap["status"] == "numerical_fault"
    assert any(e.action == "fault" for e in rt.pendant_log())
    rt.reset()
    assert rt.snapshot()["status"] == "ok"


def test_at_rest_waits_for_a_negative_impulse_shaper_to_finish():
    # a +1/-1/+1 shaper's output is 0 between its pulses after a release, with the last
    # impulse still to come: "at rest" then would let a config swap happen mid-move
    from shapers import ImpulseSequence

    rt = Runtime(clock=HandClock())
    rt.set_shaper("bridge", ImpulseSequence([0.0, 1.5, 3.0], [1.0, -1.0, 1.0]), None, True)
    rt.press("bridge", +1, source="test", hold_s=60)
    rt.advance(0.2)  # a short jog: the three pulses do not overlap, silence between them
    rt.release(source="test")
    rested_at = None
    for _ in range(400):
        rt.advance(0.01)
        x = rt.drive("bridge").position
        if rested_at is None and rt.at_rest():
            rested_at = x
        if rested_at is not None:
            assert rt.at_rest() and x == rested_at  # nothing moves once it says so
    assert rested_at is not None


def test_switching_shaping_on_at_rest_never_moves_the_crane():
    # the shaper keeps its input history while off (a switch mid-move stays smooth);
    # switched on at rest, that stale history must not replay as motion
    rt = Runtime(clock=HandClock())
    rt.set_shaper("bridge", None, None, False)
    rt.press("bridge", +1, source="test", hold_s=60)
    rt.advance(2.0)
    rt.release(source="test")
    rt.advance(0.5)
    assert rt.at_rest()
    x = rt.drive("bridge").position
    rt.set_shaper("bridge", None, None, True)
    rt.advance(4.0)
    assert rt.drive("bridge").position == x


def test_custom_shaper_survives_reset():
    from shapers import ImpulseSequence

    rt = Runtime(clock=HandClock())
    seq = ImpulseSequence([0.0, 0.7, 1.9], [0.25, 0.5, 0.25])
    rt.set_shaper("bridge", seq, None, True)  # no spec: labelled "custom"
    rt.reset()
    sh = rt.shaper("bridge")
    assert sh["label"] == "custom" and sh["spec"] is None
    assert sh["times"] == pytest.approx([0.0, 0.7, 1.9])
    assert sh["amplitudes"] == pytest.approx([0.25, 0.5, 0.25])


def test_config_changes_only_at_rest():
    rt = Runtime(clock=HandClock())
    rt.press("bridge", +1, source="test", hold_s=60)
    run(rt, 0.5)
    with pytest.raises(ConflictError):
        rt.set_config(rt.config.replace(cable_length_1=1.0, cable_length_2=1.0))
    rt.release()
    run(rt, 5.0)
    rt.set_config(rt.config.replace(cable_length_1=1.0, cable_length_2=1.0))
    f = min(abs(m.frequency_hz - np.sqrt(9.81) / (2 * np.pi)) for m in rt.modes)
    assert f < 1e-4
    # the trolley ZV is re-derived from the new modes: half the 1 m pendulum's period
    f_pend = np.sqrt(9.81 / 1.0) / (2 * np.pi)
    assert rt.shaper("trolley")["times"][1] == pytest.approx(0.5 / f_pend, rel=1e-4)


def test_thread_keeps_wall_clock():
    rt = Runtime()
    rt.start()
    try:
        clock_pairs(rt, 0.1)  # past start-up
        sim, elapsed = clock_pairs(rt, 1.0)
    finally:
        rt.stop()
    assert sim == pytest.approx(elapsed, abs=0.05)
    assert rt.overruns == 0


def test_min_trolley_separation_and_hoist_limits_hold():
    rt = Runtime(clock=HandClock())
    rt.press("trolley", +1, unit=1, source="test", hold_s=60)  # trolley 1 toward trolley 2
    run(rt, 8.0, every=0.05)
    a = rt.snapshot().axes
    assert a["trolley_2"].position - a["trolley_1"].position >= 1.65 - 1e-9
    assert a["trolley_1"].velocity == 0.0
    # the guard's stop is the channel's own state too: no command left winding down
    assert rt.drive("trolley_1").commanded == 0.0
    rt.release()
    rt.advance(0.001)
    assert rt.axis_idle("trolley")
    # trolleys 0.65 m closer than the payload is long: hoisting up splays the cables,
    # and the reach guard stops it before the four-bar locks
    rt.press("hoist", +1, unit="both", source="test", hold_s=60)
    run(rt, 20.0, every=0.1)
    a = rt.snapshot().axes
    sep = a["trolley_2"].position - a["trolley_1"].position
    reach = abs(sep - 2.3) / (a["hoist_1"].position + a["hoist_2"].position)
    assert 0.45 < reach <= 0.5 + 1e-6
    assert rt.snapshot()["status"] == "ok"
    assert a["hoist_1"].velocity == 0.0


def test_hoist_stops_at_cable_minimum():
    rt = Runtime(clock=HandClock())
    rt.press("hoist", +1, unit="both", source="test", hold_s=60)  # up: cables shorten
    run(rt, 16.0, every=0.1)
    a = rt.snapshot().axes
    lo = rt.config.limits.cable_min
    assert lo - 1e-9 <= a["hoist_1"].position <= lo + 1e-3
    assert a["hoist_1"].velocity == 0.0
    rt.release()
    rt.press("hoist", -1, unit=2, source="test", hold_s=60)  # lower hoist 2 only
    run(rt, 3.0, every=0.1)
    a = rt.snapshot().axes
    assert a["hoist_2"].position > a["hoist_1"].position + 0.2
    assert rt.snapshot()["status"] == "ok"


def test_every_hold_lapses_on_the_wall_clock_unless_renewed():
    now = [50.0]
    rt = Runtime(clock=lambda: now[0])  # leases run on the wall clock, moved by hand here
    rt.press("bridge", +1, source="rest")  # no hold_s: the 0.5 s REST lease
    rt.press("trolley", +1, source="ws:3", hold_s=0.5)
    now[0] += 0.4
    rt.press("bridge", +1, source="rest")  # the same press again renews it
    rt.renew("ws:3")  # any websocket message does
    now[0] += 0.4  # 0.8 s after the first presses: both still held
    run(rt, 0.01)
    assert rt.pendant_state().held == ("bridge+1", "trolley_1+1", "trolley_2+1")
    assert rt.pendant_state().counts["press:bridge+1"] == 1  # a renewal is no new push
    now[0] += 0.11  # past both leases: released, logged as the dead man
    run(rt, 0.01)
    assert rt.pendant_state().held == ()
    lapsed = [e for e in rt.pendant_log() if e.action == "deadman"]
    assert {e.source for e in lapsed} == {"rest", "ws:3"}
    with pytest.raises(ValueError, match="hold_s"):
        rt.press("bridge", +1, source="rest", hold_s=61)


def test_the_in_memory_log_is_a_ring_but_a_trial_keeps_its_whole_log(tmp_path):
    from app.infra.storage import Store
    from app.live.pendant import LOG_KEEP
    from app.study.course import Course
    from app.study.trials import TrialMonitor, TrialSpec

    rt = Runtime(clock=HandClock())
    store = Store(tmp_path)
    mon = TrialMonitor(rt, Course(), TrialSpec(1.0, True), participant="p1", store=store)
    n = LOG_KEEP + 2500
    for _ in range(n):
        rt.release("bridge", source="ws:9")  # each one is logged
    assert rt.pendant_log_length() == n
    assert len(rt.pendant_log(0)) == LOG_KEEP  # memory holds the latest LOG_KEEP only
    assert rt.pendant_log(0)[0] is rt.pendant_log(n - LOG_KEEP)[0]
    mon.abort("test")
    logged = store.events(mon.trial_id)
    assert sum(e["action"] == "release" for e in logged) == n  # SQLite has all of it


@pytest.mark.parametrize("shaped", [True, False])
@pytest.mark.parametrize("mode", ["hold", "step"])
def test_the_predicted_stop_is_where_the_axis_stops(shaped, mode):
    """Taken while the axis still runs (held, coasting through its shaper, or in a fixed
    step), the prediction must be the position the physics ends at."""
    rt = Runtime(clock=HandClock())
    rt.set_shaper("bridge", None, None, shaped)
    rt.set_pendant_mode(mode)
    rt.press("bridge", +1, source="test", hold_s=60)
    rt.advance(1.5)
    held = rt.snapshot().axes["bridge"].stop_at  # if let go now
    rt.release(source="test")
    rt.advance(0.2)  # an unshaped stop from full speed takes 0.33 s
    coasting = rt.snapshot().axes["bridge"]
    assert coasting.velocity != 0.0  # still moving when predicted
    run(rt, 12.0)
    final = rt.drive("bridge").position
    assert rt.at_rest() and final > 2.3
    assert coasting.stop_at == pytest.approx(final, abs=1e-9)
    if mode == "step":  # a fixed step ends where it ends, whenever it is asked
        assert held == pytest.approx(final, abs=1e-9)


def test_the_compiled_chain_follows_the_python_rules_it_compiles():
    """app.live.chain runs the servo law and the streaming shaper compiled; on random
    inputs they give what plant.drives.AxisServo and shapers.StreamingShaper give."""
    import numpy as np

    from app.live import chain
    from plant.drives import AxisServo
    from shapers import StreamingShaper, parse_spec

    rng = np.random.default_rng(7)
    servo = AxisServo(1.0, 0.33, 0.0, 10.0)
    for _ in range(2000):
        v_cmd, x, v = rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 10.2), rng.uniform(-0.4, 0.4)
        a = chain.accel_at(v_cmd, 1e-3, x, v, 1.0, 0.33, 0.0, 10.0)
        assert a == servo.accel_at(v_cmd, 1e-3, x, v)
    ref = StreamingShaper(parse_spec("zv:0.384*zv:0.454"), 1e-3, 4.0)
    mine = StreamingShaper(parse_spec("zv:0.384*zv:0.454"), 1e-3, 4.0)
    for k in range(5000):
        u = float(rng.normal()) if k < 3000 else 0.0
        assert chain.push(*mine.state, u) == ref.step(u)
        if k % 250 == 0:
            assert chain.pending(*mine.state) == pytest.approx(ref.pending(0.0), abs=1e-9)
    assert mine.quiet == ref.quiet and mine.empty == ref.empty


def test_live_rows_show_hoisting_up_as_positive():
    """The Drive tab's plots and CSV: a hoist's drive position is its cable length, so
    hoisting up is a negative rate there; the panel shows it as positive."""
    from app.viser.drive_panel import CSV_HEADER, live_csv, live_rows

    rt = Runtime(clock=HandClock())
    rt.press("hoist", 1, source="test", hold_s=60)
    for _ in range(30):
        rt.advance(0.05)
    raw = rt.history()
    shown = live_rows(rt.history(60.0))
    k = CSV_HEADER.index("hoist_1_up_m_s")
    assert raw[-1, k] < 0 < shown[-1, k] and shown[-1, k] == -raw[-1, k]
    assert rt.cable_lengths()[0] < rt.config.cable_length_1  # it did go up
    lines = live_csv(rt.history()).decode().splitlines()
    assert lines[0].split(",") == list(CSV_HEADER) and len(lines) == len(shown) + 1


def test_a_move_by_distance_ends_there_at_16x_with_the_gil_contended():
    """move_by (identification's reference move) is planned in simulated time by the
    physics thread: at 16x, with another Python thread fighting for the GIL, the bridge
    still ends exactly `distance` on (the BCB covers it: v_max^2/a_max < 1 m here), in
    hold mode, and at_rest() is False from the call on (the step waits to be taken)."""
    import threading
    import time

    rt = Runtime()
    rt.start()
    stop = threading.Event()

    def hog() -> None:  # pure Python: holds the GIL between its switch intervals
        while not stop.is_set():
            sum(range(20000))

    t = threading.Thread(target=hog, daemon=True)
    t.start()
    try:
        rt.set_time_scale(16.0)
        x0 = rt.drive("bridge").position
        assert rt.pendant_state().mode == "hold"
        assert rt.move_by("bridge", +1, 1.0, source="test")
        assert not rt.at_rest()  # taken by the next batch, not yet
        deadline = time.monotonic() + 30
        while not rt.at_rest():
            assert time.monotonic() < deadline, "the move never ended"
            time.sleep(0.005)
        x1 = rt.drive("bridge").position
        with pytest.raises(ConflictError, match="outside its travel"):
            rt.move_by("bridge", +1, 20.0, source="test")  # past the 10 m runway
        with pytest.raises(ValueError, match="distance"):
            rt.move_by("bridge", +1, -1.0, source="test")
    finally:
        stop.set()
        rt.stop()
    assert x1 - x0 == pytest.approx(1.0, abs=1e-9)
