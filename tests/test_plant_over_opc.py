"""A crane behind OPC UA (issue 31): `serve --plant` driving `dualhoist virtual-plc`.
Real processes on loopback: the same shaped move as on the simulation, a PLC killed
mid-move, our side frozen, the link's round trip, and bad endpoints and mappings."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import time
import urllib.request

import pytest
from serving import start_serve, stop_serve

from app.opcua.mapping import CHANNELS, load_map, virtual_plc_map
from app.opcua.plc_link import PlcLink
from app.opcua.virtual_plc import VirtualPlc
from plant import nominal

# one worker runs the module: its servers start once, not once per xdist worker
pytestmark = pytest.mark.xdist_group("plant-over-opc")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEP_M = 1.2
# the PLC plays each setpoint back at its source time plus this: longer than the stalls
# of a loaded test host (30-50 ms measured), so the shaped profile arrives whole
PLAYOUT_MS = 60


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rest(urls: dict, method: str, path: str, body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(urls["api"] + path, data=data, method=method,
                                 headers={"content-type": "application/json"})  # fmt: skip
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def until(cond, timeout: float, what: str, every: float = 0.01) -> float:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return time.monotonic() - t0
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def start_plc(*extra: str) -> tuple[subprocess.Popen, str]:
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "app.cli", "virtual-plc", "--port", str(port),
                             *extra], cwd=ROOT, stdout=subprocess.PIPE, text=True)  # fmt: skip
    line = proc.stdout.readline()
    assert "virtual PLC" in line, line
    return proc, f"opc.tcp://127.0.0.1:{port}/dualhoist/"


def stopped_after(url: str, act, limit_s: float, why: str) -> tuple[float, bool, float]:
    """Watch the PLC over a plain asyncua client: once the bridge runs at full speed,
    act(); then seconds until its ActualSpeed reads 0 (failing past limit_s), whether
    its watchdog tripped, and its watchdog time."""
    from asyncua import Client, ua

    async def watch() -> tuple[float, bool, float]:
        async with Client(url, timeout=10) as c:
            idx = await c.get_namespace_index("urn:dualhoist:crane")
            speed = c.get_node(ua.NodeId("Bridge.ActualSpeed", idx))
            t0 = time.monotonic()
            while await speed.read_value() < 0.3:  # full speed: 0.33 m/s
                assert time.monotonic() - t0 < 10, "the bridge never got going"
                await asyncio.sleep(0.01)
            act()
            acted = time.monotonic()
            while await speed.read_value() != 0.0:
                assert time.monotonic() - acted < limit_s, why
                await asyncio.sleep(0.01)
            stopped = time.monotonic() - acted
            tripped = await c.get_node(ua.NodeId("Watchdog.Tripped", idx)).read_value()
            watchdog = await c.get_node(ua.NodeId("Watchdog.TimeS", idx)).read_value()
            return stopped, tripped, watchdog

    return asyncio.run(watch())


def residual_sway_m(urls: dict, shaped: bool) -> float:
    """One fixed 1.2 m bridge step; then half the peak-to-peak of hook 1's x offset from
    its cable top over 8 s once the bridge has stopped (both cranes alike)."""
    rest(urls, "PUT", "/api/shapers/bridge", {"enabled": shaped})
    rest(urls, "PUT", "/api/pendant", {"mode": "step", "step_x": STEP_M})
    s0 = rest(urls, "GET", "/api/state")
    x0, c0 = s0["trolleys"]["trolley1"][0], s0["axes"]["bridge"]["position"]
    assert rest(urls, "POST", "/api/pendant/step", {"axis": "bridge", "direction": 1})["accepted"]

    def stopped() -> bool:  # the commanded step over, and the crane (measured) at rest
        s = rest(urls, "GET", "/api/state")
        ax = s["axes"]["bridge"]
        done = ax["velocity"] == 0.0 and ax["steps_waiting"] == 0 and ax["position"] > c0 + 1
        return done and abs(s["trolleys"]["trolley1"][0] - x0 - STEP_M) < 5e-3

    # (polled at 5 Hz: a state request is work for the server the move runs in)
    until(stopped, 30, "the step to end", every=0.2)
    offsets = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < 8.0:
        s = rest(urls, "GET", "/api/state")
        offsets.append(s["hooks"]["hook1"][0] - s["trolleys"]["trolley1"][0])
        time.sleep(0.04)
    end = rest(urls, "GET", "/api/state")["trolleys"]["trolley1"][0]  # where the crane is
    # the whole step on either crane; streamed speed setpoints leave the PLC's drive a
    # fraction of a millimetre off the commanded end (its own position loop would close it)
    assert end == pytest.approx(x0 + STEP_M, abs=2e-3)
    return 0.5 * (max(offsets) - min(offsets))


def sways(urls: dict, shaped_moves: int = 1) -> dict[str, float]:
    """The median residual of `shaped_moves` shaped steps (each from where the last
    ended), then one unshaped (last: it swings on for minutes)."""
    shaped = [residual_sway_m(urls, True) for _ in range(shaped_moves)]
    return {"shaped": statistics.median(shaped), "unshaped": residual_sway_m(urls, False)}


def test_the_same_shaped_step_on_a_plc_sways_as_on_the_simulation(tmp_path):
    sim, sim_urls = start_serve(tmp_path / "sim")
    try:
        on_sim = sways(sim_urls)
    finally:
        stop_serve(sim)
    plc, url = start_plc("--playout-ms", str(PLAYOUT_MS))
    try:
        ext, ext_urls = start_serve(tmp_path / "plc", "--plant", url)
        try:
            assert rest(ext_urls, "GET", "/api/state")["status"] == "ok"
            on_plc = sways(ext_urls, shaped_moves=3)
        finally:
            stop_serve(ext)
    finally:
        plc.kill()
        plc.wait()
    print(f"residual sway, m: simulation {on_sim}, behind the PLC {on_plc}")
    # shaped, the step leaves next to no sway on either, the same within a millimetre
    # (issue 31). Across the link each of the shaper's 32 acceleration changes (8 impulses
    # of 0.125 m/s^2 on each of 4 ramp ends) reaches the drive a little late, and the
    # spread of that lateness leaves sway ~ 0.125 m/s^2 * lateness / omega (2.4 rad/s):
    # 0.05 mm per millisecond each. A test host is no real-time controller: on a loaded
    # one the OS stalls a process for 30-50 ms now and then (measured), and a move that
    # catches one at a change sways 1.5-3 mm. So the PLC's figure is the median of three
    # moves (the simulation's is exact in simulated time: one move).
    assert on_sim["unshaped"] > 0.01 and on_sim["shaped"] < 0.1 * on_sim["unshaped"]
    assert abs(on_plc["shaped"] - on_sim["shaped"]) <= 1e-3
    # unshaped, the PLC's crane swings as the simulation does (19 cm; a stall at one of
    # its four 1 m/s^2 ramp ends moves that by up to 1 m/s^2 * 40 ms / omega = 17 mm)
    assert on_plc["unshaped"] == pytest.approx(on_sim["unshaped"], rel=0.1)


def test_a_plc_killed_mid_move_latches_our_side_within_half_a_second(tmp_path):
    plc, url = start_plc()
    ext, urls = start_serve(tmp_path / "plc", "--plant", url)
    try:
        rest(urls, "POST", "/api/pendant/press", {"axis": "bridge", "direction": 1, "hold_s": 5})
        until(lambda: rest(urls, "GET", "/api/state")["axes"]["bridge"]["velocity"] > 0.2, 5,
              "the bridge to move")  # fmt: skip
        plc.kill()
        killed = time.monotonic()
        until(lambda: rest(urls, "GET", "/api/state")["status"] != "ok", 2, "our side to latch")
        latched = time.monotonic() - killed
        state = rest(urls, "GET", "/api/state")
        health = rest(urls, "GET", "/api/health")
    finally:
        stop_serve(ext)
        plc.wait()
    assert latched <= 0.5
    assert state["status"].startswith("link_lost") and url in state["status"]
    assert state["pendant"]["held"] == []  # every hold dropped
    assert state["axes"]["bridge"]["velocity"] == 0.0  # the setpoints stopped
    assert "link_lost" in json.dumps(health)  # and the health check says why


def test_a_frozen_supervisor_is_stopped_by_the_plc_watchdog(tmp_path):
    plc, url = start_plc()  # its default watchdog
    ext, urls = start_serve(tmp_path / "plc", "--plant", url)
    try:
        rest(urls, "POST", "/api/pendant/press", {"axis": "bridge", "direction": 1, "hold_s": 30})
        stopped, tripped, watchdog = stopped_after(
            url, lambda: os.kill(ext.pid, signal.SIGSTOP), 5, "the PLC never stopped the crane"
        )
    finally:
        os.kill(ext.pid, signal.SIGCONT)
        stop_serve(ext)
        plc.kill()
        plc.wait()
    lim = nominal().limits
    assert tripped is True
    # the watchdog, one PLC read (10 ms), one of our exchanges (10 ms), then the stop
    # from full speed at max_accel
    assert stopped <= watchdog + lim.max_velocity / lim.max_accel + 0.1
    assert stopped >= watchdog - 0.05  # the watchdog, not something sooner, stopped it


def test_the_link_round_trip_is_under_50_ms():
    plc = VirtualPlc(nominal(), "127.0.0.1", free_port(), watchdog_s=5.0)
    plc.start()
    link = PlcLink(plc.url, virtual_plc_map())
    link.connect()
    times = []
    try:
        for k in range(20):
            v = 0.1 if k % 2 == 0 else 0.0
            before = len(link.round_trips)
            link.send({"bridge": v})
            if v:
                until(lambda b=before: len(link.round_trips) > b, 2, "the feedback")
            else:
                until(lambda: link.measured().speeds["bridge"] == 0.0, 2, "the stop")
        times = list(link.round_trips)
    finally:
        link.close()
        plc.stop()
    assert len(times) == 10
    assert statistics.median(times) < 0.050


def test_an_unreachable_plc_or_a_bad_mapping_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "map.json"
    bad.write_text(json.dumps({"setpoints": {"bridge": "X"}, "positions": {}, "speeds": {}}))
    cases = [
        (["--plant", f"opc.tcp://127.0.0.1:{free_port()}/dualhoist/"], "--plant opc.tcp://"),
        (["--plant", "http://127.0.0.1:1/"], "opc.tcp://HOST:PORT"),
        (["--plant", "opc.tcp://127.0.0.1:1/", "--plant-map", str(bad)], "setpoints must name"),
        (["--plant-map", str(bad)], "need --plant"),
    ]
    for extra, says in cases:
        t0 = time.monotonic()
        r = subprocess.run([sys.executable, "-m", "app.cli", "serve", "--api-port", "0",
                            "--viser-port", "0", "--data-dir", str(tmp_path / "d"), *extra],
                           cwd=ROOT, capture_output=True, text=True, timeout=30)  # fmt: skip
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2, (extra, r.stderr)
        assert len(lines) == 1 and says in lines[0], (extra, r.stderr)
        assert time.monotonic() - t0 < 15  # never a hang


def test_a_mapping_file_names_every_node_or_is_refused(tmp_path):
    good = virtual_plc_map()
    f = tmp_path / "plc.json"
    mine = {"setpoints": good.setpoints, "positions": good.positions, "speeds": good.speeds,
            "angles": {"phi_1": "Sensors.Phi"}, "watchdog": "Comm.Alive",
            "hoist_lowering_positive": False}  # fmt: skip
    f.write_text(json.dumps(mine))
    m = load_map(f)
    assert set(m.setpoints) == set(CHANNELS) and m.angles == {"phi_1": "Sensors.Phi"}
    assert m.hoist_lowering_positive is False and m.body_state is None
    for bad, says in [
        ({"setpoints": good.setpoints}, "positions must name"),
        ({**json.loads(f.read_text()), "colour": "red"}, "unknown field 'colour'"),
        ({**json.loads(f.read_text()), "angles": {"spin": "X"}}, "angles may name"),
        ({**json.loads(f.read_text()), "watchdog": ""}, "non-empty string"),
    ]:
        f.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=says):
            load_map(f)
    f.write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        load_map(f)


def test_a_trial_on_a_crane_behind_opc_starts_where_its_course_starts():
    """A simulated trial puts the crane at the course's start; a real crane cannot be
    put anywhere, so a trial waits until it has been driven there."""
    from app.live.runtime import Runtime
    from app.live.trial_lock import ConflictError
    from app.opcua.external_plant import PlantBehindOpc
    from app.study.protocols import load_protocol, protocol_shapers, study_config

    cfg = study_config(7.0)
    off = cfg.replace(start_x=cfg.start_x + 1.0)  # where the real crane stands: 1 m on
    plc = VirtualPlc(off, "127.0.0.1", free_port(), watchdog_s=5.0)
    plc.start()
    link = PlcLink(plc.url, virtual_plc_map())
    link.connect()
    try:
        rt = Runtime(cfg, plant=PlantBehindOpc(link))
        shapers = protocol_shapers(load_protocol("cbo"), cfg)
        with pytest.raises(ConflictError, match="drive it to the course's start"):
            rt.load_trial(cfg, shapers, True, "hold", 1.2)
        rt.load_trial(off, shapers, True, "hold", 1.2)  # a course that starts where it is
        assert rt.trial.state == "loaded"
        assert rt.state().trolleys.trolley1[0] == pytest.approx(off.start_x, abs=1e-9)
    finally:
        link.close()
        plc.stop()


def test_the_printed_map_is_a_template_load_map_reads_back(tmp_path):
    r = subprocess.run([sys.executable, "-m", "app.cli", "virtual-plc", "--print-map"],
                       cwd=ROOT, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert r.returncode == 0
    f = tmp_path / "plc.json"
    f.write_text(r.stdout)
    assert load_map(f) == virtual_plc_map()  # every field, as the default mapping has it


def test_a_new_serve_takes_over_a_plc_its_last_run_left_tripped(tmp_path):
    """Quitting `serve --plant` silences the link, so the PLC's watchdog trips and
    latches; the next `serve --plant` clears that as it takes over, and drives."""
    from asyncua import Client, ua

    plc, url = start_plc()
    try:
        first, _ = start_serve(tmp_path / "a", "--plant", url)
        stop_serve(first)

        async def tripped() -> bool:
            async with Client(url, timeout=10) as c:
                idx = await c.get_namespace_index("urn:dualhoist:crane")
                node = c.get_node(ua.NodeId("Watchdog.Tripped", idx))
                t0 = time.monotonic()
                while not await node.read_value():
                    if time.monotonic() - t0 > 5:
                        return False
                    await asyncio.sleep(0.05)
                return True

        assert asyncio.run(tripped())  # the PLC latched when the first run went silent
        ext, urls = start_serve(tmp_path / "b", "--plant", url)
        try:
            x0 = rest(urls, "GET", "/api/state")["trolleys"]["trolley1"][0]
            rest(urls, "POST", "/api/pendant/press", {"axis": "bridge", "direction": 1,
                                                      "hold_s": 2})  # fmt: skip
            until(lambda: rest(urls, "GET", "/api/state")["trolleys"]["trolley1"][0] > x0 + 0.05,
                  10, "the measured crane to move")  # fmt: skip
        finally:
            stop_serve(ext)
    finally:
        plc.kill()
        plc.wait()


def _plc_in_process(c=None, watchdog_s: float = 5.0) -> tuple[VirtualPlc, PlcLink]:
    plc = VirtualPlc(c or nominal(), "127.0.0.1", free_port(), watchdog_s=watchdog_s)
    plc.start()
    link = PlcLink(plc.url, virtual_plc_map())
    link.connect()
    return plc, link


def test_a_real_crane_runs_on_the_wall_clock_no_pause_no_time_scale():
    """Paused, the command would freeze while the drives run on at their last speed; at
    16x it would ask 16 times the motion of the wall clock's: both refused, as is
    stepping ahead. 1x stays allowed (it is what runs)."""
    from app.live.runtime import Runtime
    from app.live.trial_lock import ConflictError
    from app.opcua.external_plant import PlantBehindOpc

    plc, link = _plc_in_process()
    try:
        rt = Runtime(nominal(), plant=PlantBehindOpc(link))
        assert rt.wall_clock_only
        for refused in (rt.pause, lambda: rt.set_time_scale(4.0), lambda: rt.advance(0.1)):
            with pytest.raises(ConflictError, match="wall clock"):
                refused()
        rt.set_time_scale(1.0)
        assert not rt.paused and rt.time_scale == 1.0
        assert not Runtime(nominal()).wall_clock_only  # the simulation pauses as ever
    finally:
        link.close()
        plc.stop()


def test_a_fault_on_our_side_stops_the_real_crane_at_once():
    """A fault we latch (here a bug inside a physics batch) ends the batches: the crane's
    drives must be told to stop, not left at their last speed until someone notices."""
    from app.live.runtime import Runtime
    from app.opcua.external_plant import ExternalPlant

    class Failing(ExternalPlant):
        armed = False

        def run_steps(self, accels, h):  # noqa: ANN001, ANN201
            if Failing.armed:
                raise RuntimeError("a bug in a batch")
            return super().run_steps(accels, h)

    plc, link = _plc_in_process()
    rt = Runtime(nominal(), plant=lambda c: Failing(c, link))
    rt.start()
    try:
        assert rt.press("bridge", 1, hold_s=30)
        until(lambda: plc.plant.state()["dv"][0] > 0.3, 10, "the bridge at full speed")
        Failing.armed = True
        until(lambda: rt.status.startswith("internal_error"), 2, "the fault")
        t0 = time.monotonic()
        until(lambda: plc.plant.state()["dv"][0] == 0.0, 5, "the crane to stop")
        stopped = time.monotonic() - t0
        tripped = plc.plant.state()["status"]
    finally:
        rt.stop()
        link.close()
        plc.stop()
    lim = nominal().limits
    # from full speed at max_accel, plus one exchange and one PLC read (10 ms each)
    assert stopped <= lim.max_velocity / lim.max_accel + 0.1
    assert tripped == "ok"  # stopped by our setpoints, not by its watchdog


def test_quitting_serve_stops_the_crane_itself_not_by_the_plc_watchdog(tmp_path):
    plc, url = start_plc("--watchdog-s", "5")  # a watchdog far slower than the stop
    ext, urls = start_serve(tmp_path / "plc", "--plant", url)
    try:
        rest(urls, "POST", "/api/pendant/press", {"axis": "bridge", "direction": 1, "hold_s": 30})
        # quit, as Ctrl-C or a service stop does
        stopped, tripped, _ = stopped_after(url, ext.terminate, 4.5,
                                            "nothing but the watchdog stops it")  # fmt: skip
    finally:
        stop_serve(ext)
        plc.kill()
        plc.wait()
    lim = nominal().limits
    assert tripped is False
    # shutting down (the server, the scene, the physics) then the stop at max_accel
    assert stopped <= 2.0 + lim.max_velocity / lim.max_accel
