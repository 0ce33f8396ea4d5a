"""Every REST route and the websocket, through FastAPI's TestClient (real app, real runtime)."""

import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from wall_clock import HandClock

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime


@pytest.fixture
def client(tmp_path):
    clock = HandClock()  # leases: the wall clock moves only when the test moves it
    rt = Runtime(clock=clock)  # stepped by hand: rt.advance()
    with TestClient(create_app(rt, store=Store(tmp_path))) as c:
        c.rt, c.clock = rt, clock
        yield c


def field_of(resp) -> str:
    assert resp.status_code == 422, resp.text
    return resp.json()["detail"][0]["loc"][-1]


def test_health_and_static(client):
    r = client.get("/api/health").json()
    assert r["status"] == "ok"
    assert client.get("/static/pendant.html").status_code == 200
    assert "dualhoist" in client.get("/").text
    assert client.get("/openapi.json").json()["info"]["title"] == "dualhoist"


def test_state_has_everything(client):
    s = client.get("/api/state").json()
    for key in ("time", "axes", "hooks", "angles_deg", "tensions_n", "pendant", "estop", "status"):
        assert key in s
    assert set(s["axes"]) == {"bridge", "trolley_1", "trolley_2", "hoist_1", "hoist_2"}
    # static tensions carry payload + hooks
    assert sum(s["tensions_n"]) == pytest.approx((7 + 2 * 7.65) * 9.81, rel=1e-9)


def test_config_get_put_and_errors(client):
    assert client.get("/api/config").json()["payload_mass"] == 7.0
    r = client.put("/api/config", json={"payload_mass": 70.0, "damping": True})
    assert r.status_code == 200 and r.json()["payload_mass"] == 70.0
    assert all(m["damping_ratio"] > 0 for m in client.get("/api/modes").json()["modes"])
    assert field_of(client.put("/api/config", json={"payload_mass": -1})) == "payload_mass"
    assert field_of(client.put("/api/config", json={"cable_length_1": 9})) == "cable_length_1"
    assert field_of(client.put("/api/config", json={"payload_shape": "disk"})) == "payload_shape"
    bad = client.put("/api/config", json={"no_such": 1})
    assert bad.status_code == 422 and "no_such" in bad.text
    # moving: refused with 409, configuration untouched
    client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1})
    client.rt.advance(0.5)
    r = client.put("/api/config", json={"payload_mass": 10.0})
    assert r.status_code == 409
    assert client.get("/api/config").json()["payload_mass"] == 70.0


def test_modes_route_matches_pendulum(client):
    ms = client.get("/api/modes").json()["modes"]
    f = sorted(m["frequency_hz"] for m in ms)
    assert min(abs(x - np.sqrt(9.81 / 1.5) / (2 * np.pi)) for x in f) < 1e-4


def test_press_release_step_estop_reset(client):
    rt = client.rt
    r = client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1})
    assert r.json()["accepted"] and r.json()["held"] == ["bridge+1"]
    rt.advance(3.0)
    assert client.get("/api/state").json()["axes"]["bridge"]["velocity"] > 0.2
    client.post("/api/pendant/release", json={"axis": "bridge"})
    rt.advance(5.0)
    assert client.get("/api/state").json()["axes"]["bridge"]["velocity"] == 0.0
    # trolley 2 alone
    client.post("/api/pendant/press", json={"axis": "trolley", "direction": -1, "unit": 2})
    rt.advance(1.0)
    a = client.get("/api/state").json()["axes"]
    assert a["trolley_2"]["velocity"] < 0 and a["trolley_1"]["velocity"] == 0
    client.post("/api/pendant/release")
    # fixed step through the API: refused in hold mode, with the reason; taken in step mode
    x0 = client.get("/api/state").json()["axes"]["bridge"]["position"]
    held = client.post("/api/pendant/step", json={"axis": "bridge", "direction": -1}).json()
    assert not held["accepted"] and "fixed-step mode" in held["reason"]
    client.put("/api/pendant", json={"mode": "step"})
    assert client.post("/api/pendant/step", json={"axis": "bridge", "direction": -1}).json()[
        "accepted"
    ]
    rt.advance(12.0)
    x1 = client.get("/api/state").json()["axes"]["bridge"]["position"]
    assert x1 - x0 == pytest.approx(-1.2, abs=1e-6)
    # e-stop latches until reset
    assert client.post("/api/pendant/estop").json()["estop"] is True
    assert (
        client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1}).json()[
            "accepted"
        ]
        is False
    )
    assert client.post("/api/pendant/reset").json()["estop"] is False
    ev = client.get("/api/pendant/events").json()
    actions = [e["action"] for e in ev["events"]]
    assert {"press", "release", "step", "estop", "refused", "reset"} <= set(actions)
    assert client.get("/api/pendant").json()["button_pushes"] >= 5
    assert client.get(f"/api/pendant/events?since={ev['next']}").json()["events"] == []


def test_hold_lease_expires(client):
    client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1, "hold_s": 0.05})
    client.rt.advance(0.01)
    assert client.get("/api/pendant").json()["held"] == ["bridge+1"]
    client.clock.advance(0.051)
    client.rt.advance(0.01)
    assert client.get("/api/pendant").json()["held"] == []


@pytest.mark.parametrize(
    "body,field",
    [
        ({"axis": "gantry", "direction": 1}, "axis"),
        ({"axis": "bridge", "direction": 2}, "direction"),
        ({"axis": "trolley", "direction": 1, "unit": 3}, "unit"),
        ({"axis": "bridge", "direction": 1, "hold_s": -1}, "hold_s"),
        ({"direction": 1}, "axis"),
    ],
)
def test_press_bad_input_422(client, body, field):
    assert field_of(client.post("/api/pendant/press", json=body)) == field
    assert client.get("/api/pendant").json()["held"] == []


def test_pendant_settings(client):
    r = client.put("/api/pendant", json={"mode": "step", "step_x": 1.4})
    assert r.json()["mode"] == "step" and r.json()["step_x"] == 1.4
    assert field_of(client.put("/api/pendant", json={"mode": "drift"})) == "mode"
    assert field_of(client.put("/api/pendant", json={"step_x": -2})) == "step_x"
    assert field_of(client.put("/api/pendant", json={"step_y": 0})) == "step_y"
    assert field_of(client.get("/api/pendant/events?since=-3")) == "since"


def test_shapers_get_put(client):
    s = client.get("/api/shapers/trolley").json()
    assert s["enabled"] and s["spec"].startswith("zv:")
    assert s["duration_s"] == pytest.approx(0.5 / (np.sqrt(9.81 / 1.5) / (2 * np.pi)), rel=1e-3)
    r = client.put("/api/shapers/bridge", json={"spec": "zvd:0.38"})
    assert r.status_code == 200 and len(r.json()["times"]) == 3
    r = client.put("/api/shapers/bridge", json={"times": [0, 1.0], "amplitudes": [0.5, 0.5]})
    assert (
        r.json()["label"] == "custom" and r.json()["spec"] is None and r.json()["times"] == [0, 1.0]
    )
    assert client.put("/api/shapers/bridge", json={"enabled": False}).json()["enabled"] is False
    assert field_of(client.put("/api/shapers/bridge", json={"spec": "zv:-1"})) == "spec"
    assert (
        field_of(
            client.put("/api/shapers/bridge", json={"times": [1, 0], "amplitudes": [0.5, 0.5]})
        )
        == "times"
    )
    assert (
        field_of(client.put("/api/shapers/bridge", json={"times": [0, 1], "amplitudes": [1, 1]}))
        == "amplitudes"
    )
    assert field_of(client.put("/api/shapers/bridge", json={})) == "spec"
    assert client.get("/api/shapers/gantry").status_code == 404
    assert set(client.get("/api/shapers").json()) == {"bridge", "trolley", "hoist"}
    # applying a shaper changes what the live axis does: the stop after a release lasts
    # the shaper's duration longer than the bare deceleration; ZVD at 0.4 Hz is one period
    # (2.5 s), ZV half of one, so its stop comes 1.25 s sooner (the physics clock, 1 ms)
    rt = client.rt

    def stop_time(spec: str) -> float:
        assert client.put("/api/shapers/bridge", json={"spec": spec, "enabled": True}).is_success
        client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1, "hold_s": 60})
        rt.advance(1.0)
        client.post("/api/pendant/release", json={"axis": "bridge"})
        t0 = rt.sim_time
        for _ in range(2000):
            rt.advance(0.01)
            if rt.at_rest():
                return rt.sim_time - t0
        raise AssertionError("the bridge never stopped")

    assert stop_time("zvd:0.4") - stop_time("zv:0.4") == pytest.approx(1.25, abs=0.02)


def test_shaper_change_refused_while_moving(client):
    client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1})
    client.rt.advance(0.3)
    assert client.put("/api/shapers/bridge", json={"spec": "zv:0.4"}).status_code == 409


def test_moves_route(client):
    un = client.post("/api/moves", json={"bridge": 1.2, "duration": 30}).json()
    sh = client.post(
        "/api/moves",
        json={"bridge": 1.2, "duration": 30, "bridge_shaper": "zv:0.3842*zv:0.4538*zv:0.7959"},
    ).json()
    assert un["status"] == "ok"
    assert sh["residual_pp_m"]["hook2"]["x"] < 0.01 * un["residual_pp_m"]["hook2"]["x"]
    heavy = client.post(
        "/api/moves", json={"bridge": 1.2, "duration": 5, "config": {"payload_mass": 70}}
    ).json()
    assert sum(heavy["min_tension_n"]) > 600
    assert (
        field_of(client.post("/api/moves", json={"bridge": 1.0, "bridge_shaper": "zz:1"}))
        == "bridge_shaper"
    )
    assert field_of(client.post("/api/moves", json={"bridge": 1.0, "duration": -5})) == "duration"
    assert (
        field_of(client.post("/api/moves", json={"bridge": 1.0, "config": {"payload_mass": 0}}))
        == "payload_mass"
    )
    assert field_of(client.post("/api/moves", json={})) == "bridge"
    assert field_of(client.post("/api/moves", json={"bridge": 50})) == "bridge"


def test_runtime_actions(client):
    assert client.post("/api/runtime/pause").json()["paused"] is True
    assert client.post("/api/runtime/resume").json()["paused"] is False
    client.post("/api/pendant/press", json={"axis": "bridge", "direction": 1})
    client.rt.advance(2.0)
    r = client.post("/api/runtime/reset").json()
    assert r["status"] == "ok"
    assert client.get("/api/state").json()["axes"]["bridge"]["position"] == pytest.approx(2.0)
    assert client.post("/api/runtime/explode").status_code == 404


def test_websocket_stream_press_release_and_dead_man(client):
    rt = client.rt
    with client.websocket_connect("/api/stream") as ws:
        msg = ws.receive_json()
        assert msg["type"] == "snapshot" and "axes" in msg["data"]
        ws.send_json({"type": "press", "axis": "bridge", "direction": 1, "unit": "both"})
        ws.send_json({"type": "ping"})
        while ws.receive_json()["type"] != "pong":
            pass
        assert rt.pendant_state().held == ("bridge+1",)
        ws.send_json({"type": "release", "axis": "bridge"})
        ws.send_json({"type": "bogus"})
        while (m := ws.receive_json())["type"] != "error":
            pass
        assert "bogus" in m["msg"]
        assert rt.pendant_state().held == ()
        ws.send_json({"type": "press", "axis": "hoist", "direction": 1, "unit": 1})
        ws.send_json({"type": "ping"})
        while ws.receive_json()["type"] != "pong":
            pass
    # the socket closed with hoist 1 held: the dead man released it
    assert rt.pendant_state().held == ()
    assert rt.pendant_log()[-1].action == "deadman"


def test_drive_limits_rise_only_within_physically_sound_bounds(client):
    g = client.get("/api/config").json()["gravity"]
    ok = client.put("/api/config", json={"limits": {"max_accel": 2.0, "max_velocity": 1.0}})
    assert ok.status_code == 200 and ok.json()["limits"]["max_accel"] == 2.0
    for limits, field in (
        ({"max_accel": 0.5 * g + 0.01}, "max_accel"),  # the load would tilt past 26.6 deg
        ({"max_velocity": 2.5}, "max_velocity"),
        ({"hoist_accel": 0.5 * g}, "hoist_accel"),  # lowering at g/2 halves the tension
        ({"hoist_speed": 1.5}, "hoist_speed"),
    ):
        before = client.get("/api/config").json()
        assert field_of(client.put("/api/config", json={"limits": limits})) == field
        assert client.get("/api/config").json() == before
