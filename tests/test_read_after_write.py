"""A read after a write sees it: after each command's 2xx reply, an immediate
GET /api/state shows the command's effect, with the physics thread running (the state
is built from the owner at the request, not taken from the last 30 Hz snapshot)."""

from __future__ import annotations

import math

import pytest
from fastapi.testclient import TestClient

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime
from plant import CraneConfig, modes

N = 50


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    rt = Runtime()
    rt.start()  # the physics thread publishes at 30 Hz meanwhile
    with TestClient(create_app(rt, store=Store(tmp_path_factory.mktemp("raw")))) as c:
        yield c
    rt.stop()


def state(client) -> dict:
    r = client.get("/api/state")
    assert r.status_code == 200
    return r.json()


def ok(resp) -> dict:
    assert resp.status_code == 200, resp.text
    return resp.json()


def test_estop_and_reset(live):
    for _ in range(N):
        ok(live.post("/api/pendant/estop"))
        assert state(live)["estop"] is True
        ok(live.post("/api/pendant/reset"))
        assert state(live)["estop"] is False


def test_mode_and_steps(live):
    for k in range(N):
        mode = ("step", "hold")[k % 2]
        ok(live.put("/api/pendant", json={"mode": mode}))
        assert state(live)["pendant"]["mode"] == mode
        x = 0.5 + 0.01 * k
        ok(live.put("/api/pendant", json={"step_x": x}))
        assert state(live)["pendant"]["step_x"] == x
    ok(live.put("/api/pendant", json={"mode": "hold"}))


def test_shaper_enable_and_spec(live):
    for k in range(N):
        on = bool(k % 2)
        ok(live.put("/api/shapers/trolley", json={"enabled": on}))
        s = state(live)
        assert s["shapers"]["trolley"]["enabled"] is on
        assert s["axes"]["trolley_1"]["shaping"] is on and s["axes"]["trolley_2"]["shaping"] is on
        f = 0.40 + 0.001 * k
        ok(live.put("/api/shapers/trolley", json={"spec": f"zv:{f}"}))
        sh = state(live)["shapers"]["trolley"]
        # a ZV at f: two impulses half a period apart (SPEC sec. 4)
        assert sh["spec"] == f"zv:{f}" and sh["n_impulses"] == 2
        assert sh["duration_s"] == pytest.approx(1 / (2 * f), rel=1e-12)


def test_configuration(live):
    for k in range(N):
        mass = 7.0 + 0.5 * (k % 10)
        ok(live.put("/api/config", json={"payload_mass": mass}))
        expect = sorted(m.frequency_hz for m in modes(CraneConfig(payload_mass=mass)))
        assert sorted(state(live)["modes_hz"]) == pytest.approx(expect, rel=1e-9)
    ok(live.put("/api/config", json={"payload_mass": 7.0}))


def test_pause_and_time_scale(live):
    for k in range(N):
        paused = not k % 2
        ok(live.put("/api/runtime", json={"paused": paused}))
        assert state(live)["paused"] is paused
        scale = (0.5, 2.0, 4.0)[k % 3]
        ok(live.put("/api/runtime", json={"time_scale": scale}))
        assert state(live)["time_scale"] == scale
    ok(live.put("/api/runtime", json={"paused": False, "time_scale": 1.0}))


def test_press_and_release(live):
    for k in range(N):
        d = (1, -1)[k % 2]
        body = {"axis": "trolley", "direction": d, "hold_s": 5}
        assert ok(live.post("/api/pendant/press", json=body))["accepted"]
        held = state(live)["pendant"]["held"]
        assert f"trolley_1{d:+d}" in held and f"trolley_2{d:+d}" in held
        ok(live.post("/api/pendant/release", json={"axis": "trolley"}))
        assert state(live)["pendant"]["held"] == []
    assert math.isfinite(state(live)["time"])
