"""Issue 33: once the hoists stop, a following shaper is the fixed design at the modes
the crane has now, in what the bridge channel convolves and in what REST reports.

The residual is computed here from the returned impulses by the closed residual sum
(SPEC sec. 4), at the modes of an exact modal analysis of the crane at its new cable
lengths: nothing the runtime printed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fastapi.testclient import TestClient
from wall_clock import HandClock

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime
from plant import ModeMap, axis_modes

STEP_S = 0.03  # one snapshot


def residual(times, amps, f_hz: float, zeta: float) -> float:
    """V = exp(-zeta w t_n) sqrt(C^2 + S^2) (SPEC sec. 4)."""
    t, a = np.asarray(times, float), np.asarray(amps, float)
    w = 2 * math.pi * f_hz
    wd = w * math.sqrt(1 - zeta**2)
    e = a * np.exp(zeta * w * t)
    c, s = float(e @ np.cos(wd * t)), float(e @ np.sin(wd * t))
    return math.exp(-zeta * w * t[-1]) * math.hypot(c, s)


@pytest.fixture(scope="module")
def mode_map():
    built = {}

    def build(c):
        key = repr(sorted((k, v) for k, v in c.to_dict().items() if "cable_length" not in k))
        if key not in built:
            built[key] = ModeMap.build(c, 10)
        return built[key]

    return build


def hoisted(mode_map, tmp_path, press: dict, estop_after_s: float | None = None):
    """A crane whose hoists ran (as `press` says) and came to rest; its REST client."""
    clock = HandClock()
    rt = Runtime(build_mode_map=mode_map, clock=clock)
    assert rt.wait_for_mode_map(60)
    client = TestClient(create_app(rt, store=Store(tmp_path)))
    assert client.post("/api/pendant/press", json=press).status_code == 200
    held = press["hold_s"] if estop_after_s is None else estop_after_s
    for _ in range(int(round(held / STEP_S))):
        rt.advance(STEP_S)
    if estop_after_s is None:
        clock.advance(press["hold_s"] + 0.01)  # the lease runs out: the hoists stop
    else:
        assert client.post("/api/pendant/estop").status_code == 200
    for _ in range(200):
        rt.advance(STEP_S)
        if rt.at_rest():
            break
    assert rt.at_rest()
    if estop_after_s is not None:
        client.post("/api/pendant/reset")
    return rt, client


def bridge_modes_now(rt):
    return [(m.frequency_hz, m.damping_ratio) for m in axis_modes(rt.current_config(), "bridge")]


def check_reads(rt, client) -> dict:
    """10 reads over 5 s of crane time: each the fixed ZV at the modes now (V = 0)."""
    modes_now = bridge_modes_now(rt)
    assert len(modes_now) == 3
    last = None
    for _ in range(10):
        sh = client.get("/api/shapers/bridge").json()
        assert "scheduled" not in sh["label"], sh["label"]
        for f, z in modes_now:
            assert residual(sh["times"], sh["amplitudes"], f, z) < 1e-9
        # the channel convolves what REST reports (the owner reads it from the channel)
        seq = rt.shaper_sequence("bridge")
        assert np.allclose(seq.times, sh["times"]) and np.allclose(seq.amplitudes, sh["amplitudes"])
        last = sh
        for _ in range(17):  # 0.5 s
            rt.advance(STEP_S)
    return last


def sway_after_step(rt, client, seconds: float = 12.0) -> float:
    """Peak-to-peak of phi_1 over `seconds` after a 1.2 m fixed bridge step has ended."""
    client.put("/api/pendant", json={"mode": "step", "step_x": 1.2})
    assert client.post("/api/pendant/step", json={"axis": "bridge", "direction": 1}).json()[
        "accepted"
    ]
    for _ in range(400):
        rt.advance(STEP_S)
        if rt.axis_idle("bridge"):
            break
    assert rt.axis_idle("bridge")
    phi = []
    for _ in range(int(seconds / STEP_S)):
        rt.advance(STEP_S)
        phi.append(rt.hook_angles()[0])
    return float(np.ptp(phi))


def test_after_a_hoist_up_and_rest_the_bridge_runs_the_fixed_zv_at_the_modes_now(
    mode_map, tmp_path
):
    press = {"axis": "hoist", "direction": 1, "unit": "both", "hold_s": 7}
    rt, client = hoisted(mode_map, tmp_path, press)
    assert rt.cable_lengths() == pytest.approx((0.8, 0.8), abs=0.01)
    check_reads(rt, client)
    # a bridge step made now: the closed form says V = 0 at every bridge mode, so what is
    # left is the plant's nonlinearity only; the same step unshaped leaves the sway the
    # shaper removes. 2.5 % (the stale schedule) would show well above the bound.
    shaped = sway_after_step(rt, client)
    client.put("/api/shapers/bridge", json={"enabled": False})
    rt.steady()
    unshaped = sway_after_step(rt, client)
    assert unshaped > math.radians(2)
    assert shaped < 0.01 * unshaped


@pytest.mark.parametrize(
    "press, estop_after_s",
    [
        ({"axis": "hoist", "direction": -1, "unit": "both", "hold_s": 5}, None),  # down
        ({"axis": "hoist", "direction": 1, "unit": 1, "hold_s": 5}, None),  # cable 1 only
        ({"axis": "hoist", "direction": 1, "unit": "both", "hold_s": 20}, 3.0),  # e-stop
    ],
    ids=["down", "one-cable", "estop"],
)
def test_the_same_after_a_hoist_down_one_cable_or_an_estop(
    mode_map, tmp_path, press, estop_after_s
):
    rt, client = hoisted(mode_map, tmp_path, press, estop_after_s)
    l1, l2 = rt.cable_lengths()
    assert max(abs(l1 - 1.5), abs(l2 - 1.5)) > 0.2  # the cables really changed
    check_reads(rt, client)
