"""Issue 32: how many cranes one machine runs at real time. `serve --cranes N`, every
crane's bridge driven (one way, short of its end stop), with and without
a page open on each crane (the page stand-in of tests/viser_page.py: the server's side
of a page), each crane's real-time factor read from its own clock over a window."""

from __future__ import annotations

import contextlib
import json
import time
import urllib.request
from urllib.parse import urlparse

from conftest import readme_row, table
from serving import start_serve, stop_serve
from viser_page import open_page

WINDOW_S = 10.0
REAL_TIME = 0.98  # the bar: at least this factor on every crane
NO_PAGE = (4, 8, 12, 16, 20)  # 20: the most `serve --cranes` takes
WITH_PAGE = (2, 4, 6, 8, 10, 12, 14, 16, 20)


def _get(api: str, path: str) -> dict:
    with urllib.request.urlopen(api + path, timeout=30) as r:
        return json.loads(r.read())


def _press(api: str, path: str, direction: int) -> None:
    body = json.dumps({"axis": "bridge", "direction": direction, "hold_s": 4.0}).encode()
    req = urllib.request.Request(api + path, data=body, method="POST",
                                 headers={"content-type": "application/json"})  # fmt: skip
    urllib.request.urlopen(req, timeout=30).read()


def _prefix(i: int) -> str:
    return "/api" if i == 1 else f"/api/cranes/{i}"


def _factors(n: int, pages: bool, tmp) -> list[float]:
    proc, urls = start_serve(tmp / f"c{n}{pages}", "--cranes", str(n))
    api = urls["api"]
    try:
        ports = [urlparse(_get(api, _prefix(i) + "/health")["viser"]).port for i in range(1, n + 1)]
        with contextlib.ExitStack() as stack:
            if pages:
                for port in ports:
                    stack.enter_context(open_page(port))
                deadline = time.monotonic() + 120
                while any(_get(api, _prefix(i) + "/health")["pages"] != 1
                          for i in range(1, n + 1)):  # fmt: skip
                    assert time.monotonic() < deadline, "the pages' panels were never built"
                    time.sleep(0.2)
            deadline = time.monotonic() + 600
            while not all(_get(api, _prefix(i) + "/modes")["map_ready"]
                          for i in range(1, n + 1)):  # fmt: skip
                assert time.monotonic() < deadline, "the mode maps were never built"
                time.sleep(0.5)  # start-up's last work: the steady state is what counts
            for i in range(1, n + 1):
                _press(api, _prefix(i) + "/pendant/press", 1)
            t0 = [(_get(api, _prefix(i) + "/state")["time"], time.monotonic())
                  for i in range(1, n + 1)]  # fmt: skip
            end = time.monotonic() + WINDOW_S
            while time.monotonic() < end:  # a measurement window, renewing the holds
                time.sleep(1.0)  # (10 s at 0.33 m/s from x = 2 m stays inside the runway)
                for i in range(1, n + 1):
                    _press(api, _prefix(i) + "/pendant/press", 1)
            t1 = [(_get(api, _prefix(i) + "/state")["time"], time.monotonic())
                  for i in range(1, n + 1)]  # fmt: skip
    finally:
        stop_serve(proc)
    return [(b[0] - a[0]) / (b[1] - a[1]) for a, b in zip(t0, t1)]


def test_bench_cranes_at_real_time(tmp_path):
    rows, most = [], {False: 0, True: 0}
    for pages, counts in ((False, NO_PAGE), (True, WITH_PAGE)):
        for n in counts:
            f = _factors(n, pages, tmp_path)
            ok = min(f) >= REAL_TIME
            rows.append([n, "a page each" if pages else "no page", f"{min(f):.3f}",
                         f"{sum(f) / n:.3f}", "yes" if ok else "no"])  # fmt: skip
            if not ok:
                break  # past where it stops
            most[pages] = n
    table(f"serve --cranes N, every bridge driven: real-time factor over {WINDOW_S:g} s",
          ["N", "pages", "slowest crane", "mean", f">= {REAL_TIME}"], rows)  # fmt: skip
    readme_row(
        "serve --cranes N at real time (every crane >= 0.98, bridges driven): most cranes "
        "with a page each / with no page (goals 8 / 20)",
        f"{most[True]} / {most[False]} (tried {', '.join(map(str, WITH_PAGE))} / "
        f"{', '.join(map(str, NO_PAGE))})",
    )
