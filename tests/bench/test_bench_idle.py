"""Issue 32: what `dualhoist serve` costs with nobody watching, and per open page,
thread by thread from /proc (the physics and scene threads carry kernel names)."""

from __future__ import annotations

import time
from urllib.parse import urlparse

from conftest import readme_row, table
from proc_cpu import thread_cpu
from serving import start_serve, stop_serve
from viser_page import open_page

WINDOW_S = 20.0


def _shares(pid: int) -> dict[str, float]:
    """Per thread name, the share of one core over WINDOW_S; "all": the process."""
    a, t0 = thread_cpu(pid), time.monotonic()
    time.sleep(WINDOW_S)  # a measurement window, not a wait for an event
    b, dt = thread_cpu(pid), time.monotonic() - t0
    shares = {k: (b[k] - a.get(k, 0.0)) / dt for k in b}
    shares["all"] = sum(shares.values())
    return shares


def test_bench_serve_idle_and_per_page(tmp_path):
    proc, urls = start_serve(tmp_path / "idle")
    try:
        time.sleep(3.0)  # past start-up (imports, first snapshots)
        idle = _shares(proc.pid)
        port = urlparse(urls["viser"]).port
        with open_page(port):
            time.sleep(2.0)  # past the page's first state (its panels are built)
            page = _shares(proc.pid)
            with open_page(port), open_page(port):
                time.sleep(2.0)
                three = _shares(proc.pid)
    finally:
        stop_serve(proc)

    def pct(s: dict[str, float], *names: str) -> str:
        return f"{100 * sum(s.get(k, 0.0) for k in names):.1f} %"

    rows = []
    for label, s in (("no page", idle), ("one page", page), ("three pages", three)):
        others = s["all"] - s.get("dh-physics", 0.0) - s.get("dh-scene", 0.0)
        rows.append([label, pct(s, "all"), pct(s, "dh-physics"), pct(s, "dh-scene"),
                     f"{100 * others:.1f} %"])  # fmt: skip
    table("serve: CPU with no page open and with one (one core = 100 %)",
          ["", "process", "physics", "scene", "others"], rows)  # fmt: skip
    named = ("all", "dh-physics", "dh-scene")
    print("no page, other threads:",
          {k: f"{100 * v:.2f} %" for k, v in idle.items() if v and k not in named})  # fmt: skip
    readme_row("serve CPU, no page open: process / physics thread / scene thread",
               " / ".join(pct(idle, k) for k in named))  # fmt: skip
    readme_row("serve CPU, one page open (the server's side): process / scene thread",
               f"{pct(page, 'all')} / {pct(page, 'dh-scene')}")  # fmt: skip
    # each page has its own panels (readout, plots): what a page past the first adds
    per_page = (three["all"] - page["all"]) / 2
    readme_row("serve CPU per open page past the first (one page -> three, / 2)",
               f"{100 * per_page:.1f} %")  # fmt: skip
