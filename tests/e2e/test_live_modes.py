"""Issue 12: the live modes follow hoisting, on the real `dualhoist serve`."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
import websockets.sync.client as ws_client
from serving import start_serve, stop_serve
from test_safety import Api, wait_for


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    proc, urls = start_serve(tmp_path_factory.mktemp("follow"))
    yield urls
    stop_serve(proc)


def cli_modes(l1: float, l2: float) -> list[float]:
    out = subprocess.run(
        [sys.executable, "-m", "app.cli", "modes", "--json",
         "--set", f"cable_length_1={l1!r}", "--set", f"cable_length_2={l2!r}"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return [m["frequency_hz"] for m in json.loads(out.stdout)["modes"]]


def test_live_modes_follow_a_hoist(live):
    api = Api(live["api"])
    api.call("POST", "/api/runtime/reset")
    # the map over cable lengths is built in a child process once per configuration
    wait_for(lambda: api.call("GET", "/api/modes")[1]["map_ready"], 60, "the mode map")
    start = api.call("GET", "/api/modes")[1]
    assert start["exact"] and start["cable_lengths"] == [1.5, 1.5]
    seen: list[tuple] = []
    with ws_client.connect(live["api"].replace("http", "ws") + "/api/stream") as ws:
        ws.send(json.dumps({"type": "press", "axis": "hoist", "direction": 1}))
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3.0:  # hoisting up at 0.1 m/s, heartbeats kept up
            ws.send(json.dumps({"type": "heartbeat"}))
            m = json.loads(ws.recv(timeout=5))
            if m["type"] == "snapshot":
                seen.append((time.monotonic() - t0, tuple(m["data"]["modes_hz"])))
        ws.send(json.dumps({"type": "release", "axis": "hoist"}))
    # while hoisting the modes moved on in every snapshot (30 Hz): at least 10 Hz asked
    late = [modes for t, modes in seen if t > 1.0]
    changes = sum(a != b for a, b in zip(late, late[1:]))
    assert changes >= 2 * 20
    wait_for(lambda: api.call("GET", "/api/modes")[1]["exact"], 10, "the exact analysis")
    now = api.call("GET", "/api/modes")[1]
    l1, l2 = now["cable_lengths"]
    assert l1 < 1.5 - 0.2 and l1 == pytest.approx(l2, abs=1e-9)  # both hoisted together
    expect = cli_modes(l1, l2)
    got = [m["frequency_hz"] for m in now["modes"]]
    assert got == pytest.approx(expect, rel=0.005)
    assert got[0] > start["modes"][0]["frequency_hz"] * 1.05  # shorter cables, faster modes
    state = api.call("GET", "/api/state")[1]
    assert state["modes_hz"] == pytest.approx(expect, rel=0.005)
