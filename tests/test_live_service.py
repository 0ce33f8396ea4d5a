"""The live crane as one service: refused changes change nothing, every change is an
event, the Drive tab follows events, and nothing outside app/live reads its internals."""

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import viser
from fastapi.testclient import TestClient

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime
from app.viser.drive_panel import ControlPanel

APP = Path(__file__).resolve().parents[1] / "app"


@pytest.fixture
def client(tmp_path):
    rt = Runtime()  # stepped by hand
    with TestClient(create_app(rt, store=Store(tmp_path))) as c:
        c.rt = rt
        yield c


def observed(c) -> tuple[str, ...]:
    """Everything a refused change must leave as it was, byte for byte."""
    rt = c.rt
    sim = (rt.sim_time, rt.pose().com.tobytes(), rt.drive("bridge"), rt.modes[0].frequency_hz)
    return (
        c.get("/api/config").text,
        *(c.get(f"/api/shapers/{a}").text for a in ("bridge", "trolley", "hoist")),
        json.dumps(c.get("/api/state").json()["status"]),
        repr(sim),
    )


BAD_CONFIGS = [
    {"payload_mass": 1e308},
    {"payload_mass": 1e-300},
    {"cable_length_1": 1e308, "cable_length_2": 1e308},
    {"cable_length_1": 1e-300},
    {"gravity": 1e308},
    {"gravity": 1e-300},
    {"payload_width": -1.0},
    {"payload_shape": "hexagon"},
    {"hook_mass": 1e308},
]


@pytest.mark.parametrize(
    "change", BAD_CONFIGS, ids=lambda d: ",".join(f"{k}={v}" for k, v in d.items())
)
def test_refused_config_change_changes_nothing(client, change):
    before = observed(client)
    r = client.put("/api/config", json=change)
    assert r.status_code == 422, r.text
    field = r.json()["detail"][0]["loc"][-1]
    assert field in (*change, "config") and r.json()["detail"][0]["msg"]
    assert observed(client) == before
    assert client.post("/api/runtime/reset").status_code == 200
    assert observed(client) == before  # reset rebuilt the same crane


BAD_SHAPERS = [
    {"spec": "zv:-1"},
    {"spec": "*".join(f"zv:0.{k + 40}" for k in range(16))},  # 65,536 distinct impulses
    {"spec": "zv:" + ",".join(f"0.{k + 10}" for k in range(30))},  # 2^30 impulses
    {"times": [0, 1, 2], "amplitudes": [1.0, 1.0, 1.0]},  # sums to 3
    {"times": list(np.arange(1001) * 0.01), "amplitudes": [1 / 1001] * 1001},  # 1001 impulses
    {"times": [0, 200.0], "amplitudes": [0.5, 0.5]},  # 200 s long
    {"spec": "@/etc/passwd"},  # REST opens no file
]


@pytest.mark.parametrize("body", BAD_SHAPERS, ids=range(len(BAD_SHAPERS)))
def test_refused_shaper_change_changes_nothing(client, body):
    before = observed(client)
    r = client.put("/api/shapers/bridge", json=body)
    assert r.status_code == 422, r.text
    assert observed(client) == before
    assert client.post("/api/runtime/reset").status_code == 200
    assert observed(client) == before


def test_every_change_is_an_event(client):
    rt, seen = client.rt, []
    rt.subscribe(seen.append)
    client.put("/api/shapers/bridge", json={"enabled": False})
    client.put("/api/pendant", json={"mode": "step", "step_x": 1.3})
    client.post("/api/pendant/estop")
    client.put("/api/config", json={"cable_length_1": 1.0, "cable_length_2": 1.0})
    kinds = [e.kind for e in seen]
    assert "shaper" in kinds and "pendant" in kinds and "estop" in kinds and "config" in kinds
    sh = next(e for e in seen if e.kind == "shaper" and e.axis == "bridge")
    assert sh.enabled is False
    pend = [e for e in seen if e.kind == "pendant"][-1]
    assert pend.mode == "step" and pend.step_x == 1.3
    cfg = next(e for e in seen if e.kind == "config")
    # the trolley mode of 1 m cables: the pendulum sqrt(g / L) / 2 pi
    assert min(abs(f - np.sqrt(9.81) / (2 * np.pi)) for f in cfg.modes_hz) < 1e-4


def test_refused_trial_load_changes_nothing(client):
    from app.study.protocols import load_protocol, protocol_shapers, study_config

    rt, cfg = client.rt, study_config(7.0)
    shapers = protocol_shapers(load_protocol("cbo"), cfg)
    before = (*observed(client), rt.pendant_state().mode, rt.pendant_state().step_x)
    for mode, step in (("sideways", 1.7), ("step", 0.0), ("step", 11.0)):
        with pytest.raises(ValueError):
            rt.load_trial(cfg, shapers, True, mode, step)
        assert (*observed(client), rt.pendant_state().mode, rt.pendant_state().step_x) == before


def test_refused_press_is_logged_once(client):
    rt = client.rt
    rt.emergency_stop("test")
    n0 = rt.pendant_log_length()
    for _ in range(11):  # a second of viser hold ticks at 20 Hz, half of it
        rt.tick("bridge", 1, "both", "viser:1")
    refused = [e for e in rt.pendant_log(n0) if e.action == "refused"]
    assert len(refused) == 1


@pytest.fixture
def drive(tmp_path):
    server = viser.ViserServer(port=0, verbose=False)
    rt = Runtime()
    panel = ControlPanel(server, rt)
    yield rt, panel
    panel.close()
    server.stop()


def test_drive_tab_follows_changes_made_elsewhere(drive):
    rt, panel = drive
    rt.set_shaper("bridge", None, None, False)  # as REST or another browser would
    assert panel.shape_boxes["bridge"].value is False
    assert "bridge: **off**" in panel.shaper_text.content
    rt.set_pendant_mode("step", source="rest")
    assert panel.mode.value == "fixed-step"
    rt.set_steps(step_x=1.7)
    assert panel.step_x.value == pytest.approx(1.7)
    rt.emergency_stop("rest")
    assert "E-STOP LATCHED" in panel.banner.content
    assert all(b.disabled for b in panel.buttons)
    rt.reset_estop("rest")
    assert panel.banner.content == "" and not any(b.disabled for b in panel.buttons)


def test_blind_trial_hides_the_condition_on_the_drive_tab(drive):
    from app.study.protocols import load_protocol, protocol_shapers, study_config

    rt, panel = drive
    proto = load_protocol("cbo")
    cfg = study_config(7.0)
    for shaped in (True, False):
        rt.load_trial(cfg, protocol_shapers(proto, cfg), shaped, "hold", 1.2, blind=True)
        text = panel.shaper_text.content.lower()
        assert "shaped" not in text and " on:" not in text and "off" not in text
        assert not any(b.visible for b in panel.shape_boxes.values())
        # the snapshot the pendant page and REST clients stream carries no condition
        assert {a.shaping for a in rt.snapshot().axes.values()} == {None}
        rt.trial_state("aborted")  # the next trial loads once this one has ended
    rt.load_trial(cfg, protocol_shapers(proto, cfg), True, "hold", 1.2, blind=False)
    assert rt.snapshot().axes["bridge"].shaping is True


def test_viser_and_runtime_threads_end_with_the_server(tmp_path):
    from app.viser.app import ViserApp

    before = set(threading.enumerate())
    rt = Runtime()
    rt.start()
    ui = ViserApp(rt, Store(tmp_path), port=0)
    ui.stop()
    rt.stop()
    left = [t for t in threading.enumerate() if t not in before and t.is_alive()]
    for t in left:  # viser's own pool threads wind down after stop(); give them a moment
        t.join(timeout=5)
    assert [t.name for t in left if t.is_alive()] == []


def test_snapshot_is_one_immutable_value_serialized_once(client):
    import dataclasses

    snap = client.rt.snapshot()
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.status = "ok"
    assert snap.json is snap.json  # made once, shared by every reader
    assert client.get("/api/state").json() == json.loads(snap.json)
    # the hooks it reports are where the cables end: cable length from the cable top
    for i in (1, 2):
        d = np.subtract(getattr(snap.hooks, f"hook{i}"), getattr(snap.trolleys, f"trolley{i}"))
        assert np.linalg.norm(d) == pytest.approx(client.rt.config.cable_length_1)


def test_drive_tab_pause_step_speed_and_sway_readout(drive):
    """Crane folder: a paused crane steps exactly 0.1 s per press; Speed sets the
    runtime's clock; the readout gives the sway's peak-to-peak over the last 10 s, the
    same as the record's own angles there."""
    import numpy as np

    rt, panel = drive
    rt.press("bridge", 1, source="test", hold_s=60)
    for _ in range(40):
        rt.advance(0.05)
    rt.release(source="test")
    rt.pause()
    t0 = rt.sim_time
    panel.step_paused()
    assert rt.sim_time == pytest.approx(t0 + 0.1, abs=1e-9)
    rt.resume()
    panel.step_paused()  # not paused: nothing
    assert rt.sim_time == pytest.approx(t0 + 0.1, abs=1e-9)
    panel.set_speed("0.25x")
    assert rt.time_scale == 0.25
    panel.set_speed("1x")
    for _ in range(20):
        rt.advance(0.05)
    panel.update_readout(rt.snapshot())  # the Snapshot itself, as the scene loop passes it
    hist = rt.history()
    last = hist[hist[:, 0] >= hist[-1, 0] - 10.0]
    want = np.ptp(last[:, 1], axis=0)  # phi_1 over the last 10 s of the record
    assert f"phi {want:.2f} /" in panel.readout.content and want > 0.1


def test_drive_plots_keep_sensible_ranges(drive):
    """Idle: angles at +/- 5 deg (not an autoscaled -0 / -0 / -0), velocities to the
    axes' limit; a swing larger than 5 deg widens the angle scale to hold it."""
    import numpy as np

    rt, panel = drive
    rt.advance(1.0)
    panel.update_plots()
    assert panel.angle_plot.scales["y"]["range"] == [-5.0, 5.0]
    v_max = max(rt.drive(ch).max_velocity for ch in ("bridge", "trolley_1", "hoist_1"))
    lo, hi = panel.vel_plot.scales["y"]["range"]
    assert -lo == hi >= v_max
    rt.set_shaper("bridge", None, None, False)
    rt.press("bridge", 1, source="test", hold_s=60)
    for _ in range(60):
        rt.advance(0.05)
    rt.release(source="test")
    for _ in range(60):
        rt.advance(0.05)
    panel.update_plots()
    peak = float(np.max(np.abs(rt.history()[-300:, 1:5])))
    assert peak > 5.0  # an unshaped bridge move swings more than the idle range
    assert panel.angle_plot.scales["y"]["range"][1] >= peak


def test_the_scene_loop_draws_every_frame_without_an_error(tmp_path):
    """The viser side's loop (scene, readout, plots) on a running crane: frames come,
    none raises, and the readout shows the live figures."""
    from viser_page import open_page

    from app.viser.app import ViserApp

    rt = Runtime()
    rt.start()
    ui = ViserApp(rt, Store(tmp_path), port=0)
    try:
        with open_page(ui.port):  # (the loop draws for open pages only)
            rt.press("bridge", 1, source="test", hold_s=60)
            deadline = time.monotonic() + 30
            while ui.frames < 40 and time.monotonic() < deadline:
                time.sleep(0.05)  # counting the loop's frames, with a deadline
            rt.release(source="test")
            readout = ui.wait_for_pages(1, 30)[0].drive.readout.content
        assert ui.frames >= 40
        assert ui.errors == 0, ui.last_error
        assert "real time" in readout and "sway p-p" in readout
    finally:
        ui.stop()
        rt.stop()


def test_drive_velocity_plot_marks_press_release_estop_and_trial_start(drive):
    """Issue 18: each pendant action and a trial's start shows as a spike on the velocity
    plot, at the plot's top, at the simulated time it happened."""
    import numpy as np

    from app.viser.drive_panel import MARKS

    rt, panel = drive
    rt.load_trial(rt.config, {}, shaped=True, pendant_mode="hold", step_x=1.0)
    rt.advance(0.5)
    when = {"trial start": rt.sim_time}
    rt.trial_state("running")  # a trial monitor's report, which the panel hears by event
    rt.advance(0.5)
    when["press"] = rt.sim_time
    rt.press("bridge", 1, source="test", hold_s=60)
    rt.advance(1.0)
    when["release"] = rt.sim_time
    rt.release(source="test")
    rt.advance(1.0)
    when["e-stop"] = rt.sim_time
    rt.emergency_stop("test")
    rt.advance(0.5)
    panel.update_plots()
    data = [np.asarray(d) for d in panel.vel_plot.data]
    labels = [s["label"] for s in panel.vel_plot.series]
    t = data[0]
    lo, hi = panel.vel_plot.scales["y"]["range"]
    for kind, _ in MARKS:
        col = data[labels.index(kind)]
        marked = t[col > 0]  # (loading the trial released the pendant at t = 0 too)
        assert np.min(np.abs(marked - when[kind])) <= np.max(np.diff(t)), kind
        assert col.max() == pytest.approx(hi)  # up to the top of the fixed range


def until_true(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out after {timeout:g} s waiting for {what}"
        time.sleep(0.01)


def _thread_cpu_s(name: str) -> float | None:
    """CPU seconds (user + system) of this process' thread of that kernel name, /proc
    (None: no such thread, or not named yet)."""
    import os

    tick = os.sysconf("SC_CLK_TCK")
    for tid in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{tid}/comm") as f:
            if f.read().strip() != name:
                continue
        with open(f"/proc/self/task/{tid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / tick  # utime, stime (stat 14, 15)
    return None


def test_the_scene_publisher_works_only_while_a_page_is_open(tmp_path):
    """Issue 32: with no page open the scene thread draws nothing and costs (next to)
    no CPU; a page's connect starts it, the last page's close stops it. Windows are
    counted in the physics' own snapshots (30 a second), not slept."""
    from viser_page import open_page

    from app.viser.app import ViserApp

    rt = Runtime()
    rt.start()
    ui = ViserApp(rt, Store(tmp_path), port=0)

    def snapshots(n: int) -> float:  # wall seconds for n more snapshots, driven crane
        seq, t0 = rt.snapshot_seq, time.monotonic()
        until_true(lambda: rt.snapshot_seq >= seq + n, 30, "snapshots")
        return time.monotonic() - t0

    try:
        until_true(lambda: _thread_cpu_s("dh-scene") is not None, 10, "the named thread")
        rt.press("bridge", 1, source="test", hold_s=60)  # a moving crane: frames to draw
        cpu0, frames0 = _thread_cpu_s("dh-scene"), ui.frames
        idle_s = snapshots(60)
        idle_cpu = _thread_cpu_s("dh-scene") - cpu0
        assert ui.frames == frames0 == 0 and not ui.watched
        with open_page(ui.port):
            until_true(lambda: ui.frames >= 30, 30, "frames for the open page")
            assert ui.watched
        until_true(lambda: not ui.watched, 10, "the publisher to stop")
        closed = ui.frames
        snapshots(60)
        assert ui.frames <= closed + 1  # (a frame under way as the page closed)
        rt.release(source="test")
    finally:
        ui.stop()
        rt.stop()
    # 0.5 % of a core (issue 32) over the idle window; clock ticks are 10 ms, so a
    # window of 2 s allows one
    assert idle_cpu <= max(0.005 * idle_s, 0.01 + 1e-9), (idle_cpu, idle_s)


def test_each_page_gets_its_own_panels_and_a_participant_the_pendant_alone(tmp_path):
    """Issue 32: a page's panels are its own, built as it connects and closed as it
    goes; a page at /participant has the Drive tab's pendant and nothing else."""
    from viser_page import open_page

    from app.viser.app import ViserApp

    rt = Runtime()
    rt.start()
    ui = ViserApp(rt, Store(tmp_path), port=0)
    try:
        with open_page(ui.port), open_page(ui.port, "/participant"):
            pages = ui.wait_for_pages(2, 30)
            assert len(pages) == 2
            by_role = {p.role: p for p in pages}
            who, them = by_role["experimenter"], by_role["participant"]
            assert who.design is not None and who.study is not None and who.identify
            assert them.design is them.study is them.identify is None
            assert not hasattr(them.drive, "shape_boxes")  # no shaping switch, not even hidden
            assert ui.newest_design() is who.design
            assert who.design.axis is not None and who.design.axis.value == "bridge"
        until_true(lambda: ui.pages() == [], 10, "the pages to close")
        assert ui.newest_design() is None
    finally:
        ui.stop()
        rt.stop()
