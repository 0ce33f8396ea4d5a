"""Issue 32: an idle `dualhoist serve` costs its physics thread and next to nothing else.

The real server, no page open, over a 20 s window read from /proc (each thread's user +
system ticks): everything but the physics thread costs at most 0.5 % of a core. What it
was before: the scene thread drew for nobody (5.9 %), the API's lease watch woke 20 times
a second and uvicorn 10 times (0.9 % between them on this machine). That the scene
publisher starts with a page and stops with the last one is
tests/test_live_service.py::test_the_scene_publisher_works_only_while_a_page_is_open."""

from __future__ import annotations

import json
import time
import urllib.request

from proc_cpu import TICK, thread_cpu
from serving import start_serve, stop_serve

WINDOW_S = 20.0
OTHERS_MAX = 0.005  # a share of one core


def _until(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.1)


def test_an_idle_server_costs_its_physics_and_at_most_half_a_percent_more(tmp_path):
    proc, urls = start_serve(tmp_path / "idle")
    try:

        def map_ready() -> bool:  # start-up's last work: the mode map over cable lengths
            with urllib.request.urlopen(urls["api"] + "/api/modes", timeout=5) as r:
                return json.load(r)["map_ready"]

        _until(map_ready, 120, "the mode map")
        _until(lambda: {"dh-physics", "dh-scene"} <= set(thread_cpu(proc.pid)), 10, "threads")
        a, t0 = thread_cpu(proc.pid), time.monotonic()
        time.sleep(WINDOW_S)  # the measurement window itself, not a wait for an event
        b, dt = thread_cpu(proc.pid), time.monotonic() - t0
    finally:
        stop_serve(proc)
    spent = {k: b[k] - a.get(k, 0.0) for k in b}
    physics = spent.pop("dh-physics")
    others = sum(spent.values())
    assert physics > 0  # the crane ran all along (1 kHz physics, 30 Hz snapshots)
    assert spent.get("dh-scene", 0.0) <= 1 / TICK  # no frame drawn for nobody
    assert others <= OTHERS_MAX * dt, {k: round(100 * v / dt, 2) for k, v in spent.items()}
