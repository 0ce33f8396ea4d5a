"""Shaper design: the panel's model code and /api/design*, saved designs, apply."""

import time
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from app.api import create_app
from app.design.service import design_modes
from app.infra.storage import Store
from app.live.runtime import Runtime
from plant import axis_modes, nominal
from shapers import ImpulseSequence, residual_vibration

# the modal analysis (validated against the thesis in test_plant_dynamics) as design input
BRIDGE = [m.frequency_hz for m in axis_modes(nominal(), "bridge")]


def bridge_modes(amplify: int | None = None) -> list[dict]:
    return [
        {"frequency_hz": f, "damping_ratio": 0.0, "role": "amplify" if i == amplify else "suppress"}
        for i, f in enumerate(BRIDGE)
    ]


@pytest.fixture
def client(tmp_path):
    rt = Runtime()
    with TestClient(create_app(rt, store=Store(tmp_path))) as c:
        c.rt, c.dir = rt, tmp_path
        yield c


def test_axis_modes_prefill_from_modal_analysis():
    tr = design_modes(nominal(), "trolley")
    assert len(tr) == 1 and tr[0].frequency_hz == pytest.approx(
        np.sqrt(9.81 / 1.5) / (2 * np.pi), rel=1e-6
    )
    br = design_modes(nominal(), "bridge")
    # thesis: swing 0.38, twist 0.45, roll 0.79 Hz (SPEC sec. 2)
    assert [m.frequency_hz for m in br] == pytest.approx([0.38, 0.45, 0.79], rel=0.015)


def test_zv_curve_is_the_closed_form(client):
    out = client.post("/api/design", json={"type": "zv", "modes": [{"frequency_hz": 0.41}]}).json()
    f = np.asarray(out["curve"]["f_hz"])
    np.testing.assert_allclose(
        out["curve"]["v"], np.abs(np.cos(np.pi * f / (2 * 0.41))), atol=1e-12
    )
    assert out["spec"] == "zv:0.41"


def test_total_shaper_curve(client):
    body = {"type": "zv", "modes": [{"frequency_hz": 0.41}], "move": {"distance": 1.2}}
    out = client.post("/api/design", json=body).json()
    from shapers import trapezoid_shaper

    tot = trapezoid_shaper(1.2, 1.0, 0.33).convolve(
        ImpulseSequence(out["times"], out["amplitudes"])
    )
    f = np.asarray(out["total_curve"]["f_hz"])
    np.testing.assert_allclose(out["total_curve"]["v"], residual_vibration(tot, f), atol=1e-12)


def test_infeasible_designs_say_why(client):
    # proven infeasible by the LP alone: no grid design up to 12 periods of 0.04 Hz keeps
    # V <= 0.1 % over 0.04-3.8 Hz (under a second: the LP's infeasible rounds are cheap)
    modes = [{"frequency_hz": 0.4}, {"frequency_hz": 2.0}]
    r = client.post("/api/design", json={"type": "si", "vtol": 0.001, "insensitivity": 0.9,
                                          "modes": modes})  # fmt: skip
    assert r.status_code == 422 and "infeasible" in r.json()["detail"][0]["msg"]
    # one mode at 0.1 % over +/-80 %: the LP finds grid designs and only the polish fails
    # ("infeasible in practice", 4-8 s here); a loaded host may reach the 10 s budget
    # first, which is a 422 that says why as well
    r = client.post(
        "/api/design",
        json={"type": "si", "vtol": 0.001, "insensitivity": 0.8, "modes": [{"frequency_hz": 0.4}]},
    )
    msg = r.json()["detail"][0]["msg"]
    assert r.status_code == 422 and ("infeasible in practice" in msg or "budget" in msg), msg
    # provably infeasible: the same frequency both suppressed (V = 0) and amplified
    same = [{"frequency_hz": 0.4538, "role": r} for r in ("suppress", "amplify")]
    r = client.post("/api/design", json={"type": "sma", "va": 0.5, "modes": same})
    assert r.status_code == 422 and "SMA" in r.json()["detail"][0]["msg"]
    r = client.post("/api/design", json={"type": "sma", "modes": bridge_modes()})  # none amplified
    assert r.status_code == 422 and "amplif" in r.json()["detail"][0]["msg"]
    r = client.post("/api/design", json={"type": "zv", "modes": [{"frequency_hz": -1}]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "frequency_hz"
    r = client.post("/api/design", json={"type": "zq", "modes": [{"frequency_hz": 1}]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "type"


def test_evaluate_and_robustness(client):
    r = client.post(
        "/api/design/evaluate", json={"times": [0, 1.2285], "amplitudes": [0.5, 0.5]}
    ).json()
    assert r["duration_s"] == pytest.approx(1.2285)
    trolley = min(r["v_at_plant_modes"], key=lambda m: abs(m["frequency_hz"] - 0.407))
    assert trolley["v"] < 1e-3
    bad = client.post("/api/design/evaluate", json={"times": [0, -1], "amplitudes": [0.5, 0.5]})
    assert bad.status_code == 422
    rob = client.post(
        "/api/design/robustness",
        json={
            "times": [0, 1 / (2 * 0.40701)],
            "amplitudes": [0.5, 0.5],
            "axis": "trolley",
            "parameter": "cable_length",
            "low": 1.0,
            "high": 2.0,
            "n": 11,
        },
    ).json()
    rows = rob["rows"]
    assert len(rows) == 11
    mid = [row for row in rows if abs(row["value"] - 1.5) < 1e-9][0]
    assert mid["modes"][0]["v"] < 1e-3
    for row in rows:  # pendulum of the new length; ZV: V = |cos(pi f / 2 f0)|
        f = row["modes"][0]["frequency_hz"]
        assert f == pytest.approx(np.sqrt(9.81 / row["value"]) / (2 * np.pi), rel=1e-6)
        assert row["modes"][0]["v"] == pytest.approx(
            abs(np.cos(np.pi * f / (2 * 0.40701))), abs=1e-6
        )
    assert (
        client.post(
            "/api/design/robustness",
            json={
                **{"times": [0], "amplitudes": [1]},
                "axis": "trolley",
                "parameter": "payload_mass",
                "low": 5,
                "high": 1,
            },
        ).status_code
        == 422
    )


def test_save_load_delete_apply(client):
    body = {"name": "bridge-zv3", "request": {"type": "zv", "modes": bridge_modes()}}
    r = client.post("/api/designs", json=body)
    assert r.status_code == 200
    assert [d["name"] for d in client.get("/api/designs").json()["designs"]] == ["bridge-zv3"]
    d = client.get("/api/designs/bridge-zv3").json()
    assert d["params"]["type"] == "zv" and len(d["times"]) == 8
    a = client.post("/api/designs/bridge-zv3/apply", json={"axis": "bridge"}).json()
    live = client.get("/api/shapers/bridge").json()
    assert live["times"] == pytest.approx(d["times"]) and live["enabled"] is True
    assert a["spec"] == d["spec"]
    assert client.post("/api/designs/nope/apply", json={"axis": "bridge"}).status_code == 404
    assert client.post("/api/designs/bridge-zv3/apply", json={"axis": "gantry"}).status_code == 422
    bad = client.post("/api/designs", json={"name": "x", "request": {"type": "zv", "modes": []}})
    assert bad.status_code == 422
    assert client.delete("/api/designs/bridge-zv3").json() == {"deleted": "bridge-zv3"}
    assert client.get("/api/designs/bridge-zv3").status_code == 404


def test_saved_designs_survive_restart(tmp_path):
    body = {
        "name": "keep",
        "request": {"type": "ei", "vtol": 0.03, "modes": [{"frequency_hz": 0.4}]},
    }
    with TestClient(create_app(Runtime(), store=Store(tmp_path))) as c:
        saved = c.post("/api/designs", json=body).json()
    # a new app and store on the same data directory: the server restarted
    with TestClient(create_app(Runtime(), store=Store(tmp_path))) as c:
        d = c.get("/api/designs/keep").json()
    assert d["times"] == pytest.approx(saved["times"])
    assert d["params"]["vtol"] == 0.03
    assert (tmp_path / "dualhoist.sqlite3").exists()


def test_modes_route_for_axis(client):
    r = client.get("/api/design/modes/bridge").json()
    assert [m["frequency_hz"] for m in r["modes"]] == pytest.approx([0.38, 0.45, 0.79], rel=0.015)
    assert client.get("/api/design/modes/gantry").status_code == 404


def test_try_it_over_rest_shapes_the_move(client):
    """POST /api/design/try, the Design tab's Try it: a ZV at the trolley's pendulum
    frequency sqrt(g/L)/2pi leaves a small part of the unshaped sway."""
    f = np.sqrt(9.81 / 1.5) / (2 * np.pi)
    zv = {"times": [0.0, 0.5 / f], "amplitudes": [0.5, 0.5]}
    r = client.post("/api/design/try", json={**zv, "axis": "trolley", "distance": 1.0})
    assert r.status_code == 200, r.text
    res = r.json()["residual_pp_m"]
    for h in ("hook1", "hook2"):
        assert res["shaped"][h]["total"] < 0.05 * res["unshaped"][h]["total"]
    h2 = r.json()["hook2"]
    assert len(h2["t_s"]) == len(h2["shaped_m"]) == 800
    bad = client.post("/api/design/try", json={**zv, "axis": "trolley", "distance": -1})
    assert bad.status_code == 422


def test_a_design_over_its_budget_is_cancelled_and_says_so(client):
    import multiprocessing
    import time

    from app.design.jobs import DesignRunner
    from app.design.service import DesignRequest, design

    eight = {"type": "si", "modes": [{"frequency_hz": 0.3 + 0.15 * i} for i in range(8)]}
    # the budget: a quarter of what this SI's optimizer takes here, in this process and
    # warm, so it overruns on a machine of any speed (a fixed 0.3 s did not, on a quick one)
    design(DesignRequest(**eight))
    t = time.perf_counter()
    design(DesignRequest(**eight))
    budget = (time.perf_counter() - t) / 4
    runner = client.app.state.designs = DesignRunner(budget_s=budget)
    others = {p.pid for p in multiprocessing.active_children()}  # other runners' children
    t0 = time.monotonic()
    r = client.post("/api/design", json=eight)
    assert r.status_code == 422 and "budget" in r.json()["detail"][0]["msg"]
    assert time.monotonic() - t0 < 2.0 + budget
    # the design's process is gone, not kept waiting for the next call
    assert runner.pids() == []
    assert {p.pid for p in multiprocessing.active_children()} <= others
    # and the runner is free for the next design (on a budget a new child can start in)
    runner.budget_s = 30.0
    one = {"type": "zv", "modes": eight["modes"][:1]}
    assert client.post("/api/design", json=one).status_code == 200
    runner.close()


def test_busy_design_workers_answer_503(client):
    import threading
    import time

    from app.design.jobs import DesignRunner

    runner = DesignRunner(budget_s=30, workers=1)
    client.app.state.designs = runner
    th = threading.Thread(target=runner.call, args=(time.sleep, 2.0))  # holds the one worker
    th.start()
    try:
        while not runner.running():  # its call is in a child: the slot is taken
            time.sleep(0.01)
        r = client.post("/api/design", json={"type": "zv", "modes": [{"frequency_hz": 0.4}]})
        assert r.status_code == 503 and r.headers["retry-after"] == "2"
    finally:
        th.join(30)
    zv = {"type": "zv", "modes": [{"frequency_hz": 0.4}]}
    assert client.post("/api/design", json=zv).status_code == 200  # free again
    runner.close()


def test_a_design_child_waits_for_the_next_call_and_a_broken_one_is_replaced():
    """A child serves call after call (one process: no fork per redraw); one that
    overran its budget, died or raised an unexpected error is replaced, and the next
    call is answered as ever."""
    import operator
    import os
    import threading

    from app.design.jobs import DesignBudgetError, DesignRunner

    runner = DesignRunner(budget_s=1.0, workers=1)
    try:
        first = runner.call(os.getpid, wait=True)
        assert first != os.getpid()  # it ran in a child
        assert runner.call(os.getpid, wait=True) == first and runner.pids() == [first]
        with pytest.raises(DesignBudgetError):
            runner.call(time.sleep, 5.0, wait=True)
        assert runner.pids() == []  # the overrun child was killed, not kept
        second = runner.call(os.getpid, wait=True)
        assert second != first
        with pytest.raises(RuntimeError, match="died"):
            runner.call(os._exit, 3, wait=True)  # the child dies mid-call
        assert runner.pids() == []
        third = runner.call(os.getpid, wait=True)
        assert third not in (first, second)
        with pytest.raises(RuntimeError, match="ZeroDivisionError"):
            runner.call(operator.truediv, 1, 0, wait=True)  # an unexpected error in it
        assert runner.pids() == []  # not trusted with the next call
        with pytest.raises(RuntimeError, match="pickle"):  # an answer it cannot send back
            runner.call(threading.Lock, wait=True)
        assert runner.call(divmod, 7, 2, wait=True) == (3, 1)  # and answers as ever
    finally:
        runner.close()
    assert runner.pids() == []


def test_a_niced_runner_runs_its_children_below_the_server():
    """The server's mode maps run niced (app.cli.serve MAP_NICE): os.nice(0) in the
    child reads its niceness, against this process' own; a design runner is not niced."""
    import os

    from app.cli.serve import MAP_NICE
    from app.design.jobs import DesignRunner

    here = os.nice(0)
    assert DesignRunner(budget_s=30, nice=MAP_NICE).call(os.nice, 0, wait=True) == min(
        here + MAP_NICE, 19
    )
    assert DesignRunner(budget_s=30).call(os.nice, 0, wait=True) == here


def test_a_design_asked_again_is_answered_from_the_cache_bit_for_bit():
    """run_dict keeps its answers: the same request (and plant modes) again starts no
    child (a child, once started, waits in pids()), gives the child's answer bit for
    bit, in a copy of its own; a refusal is kept too, a new request is not answered from
    it, and past CACHE_SIZE the oldest goes."""
    from app.design import jobs
    from app.design.service import DesignRequest, ModeSpec

    runner = jobs.DesignRunner(budget_s=30, workers=1)
    si = DesignRequest(type="si", modes=[ModeSpec(frequency_hz=f) for f in BRIDGE])
    plant = [(f, 0.0) for f in BRIDGE]
    # SMA cannot amplify a mode it suppresses to zero: the child's own ValueError
    clash = DesignRequest(type="sma", modes=[ModeSpec(frequency_hz=0.4, role="amplify"),
                                             ModeSpec(frequency_hz=0.4)])  # fmt: skip
    try:
        first, out = runner.run_dict(si, plant, wait=True)
        with pytest.raises(ValueError, match="SMA infeasible") as refused:
            runner.run_dict(clash, wait=True)
        out["curve"]["v"][0] = 99.0  # a caller's change stays its own
        runner.close()
        assert runner.pids() == []
        again, out2 = runner.run_dict(si, plant, wait=True)
        assert np.array_equal(again.shaper.times, first.shaper.times)
        assert np.array_equal(again.shaper.amplitudes, first.shaper.amplitudes)
        assert out2["curve"]["v"][0] != 99.0 and out2["times"] == list(first.shaper.times)
        with pytest.raises(ValueError) as refused_again:
            runner.run_dict(clash, wait=True)
        assert str(refused_again.value) == str(refused.value)
        assert runner.pids() == []  # neither answer needed a child
        runner.run_dict(si, plant[:1], wait=True)  # other plant modes: a design
        assert len(runner.pids()) == 1
        for k in range(jobs.CACHE_SIZE):  # cheap designs fill the cache past `si`
            runner.run_dict(DesignRequest(type="zv", modes=[ModeSpec(frequency_hz=0.3 + k / 1e3)]))
        assert runner.cached() == jobs.CACHE_SIZE
        runner.close()
        runner.run_dict(si, plant, wait=True)
        assert len(runner.pids()) == 1  # the oldest was dropped: designed again
    finally:
        runner.close()
