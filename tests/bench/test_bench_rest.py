"""REST latency of the real `dualhoist serve`: GET /api/state on one kept-alive
connection and on a new connection per request (the ~40 ms delayed-ACK stall that
a socket without TCP_NODELAY gives a kept-alive client shows in the first figure).
And the long schemathesis run: many generated requests per operation, zero 5xx."""

import http.client
import statistics
import time
from urllib.parse import urlsplit

from conftest import readme_row, table
from fuzzing import server_errors
from serving import start_serve, stop_serve

REQUESTS = 2000


def latencies(host: str, port: int, keep_alive: bool, n: int) -> list[float]:
    out = []
    conn = http.client.HTTPConnection(host, port, timeout=10)
    for _ in range(n):
        if not keep_alive:
            conn = http.client.HTTPConnection(host, port, timeout=10)
        t0 = time.perf_counter()
        conn.request("GET", "/api/state")
        conn.getresponse().read()
        out.append(time.perf_counter() - t0)
        if not keep_alive:
            conn.close()
    return out


def pct(xs: list[float], q: float) -> float:
    return 1e3 * statistics.quantiles(xs, n=100)[int(q) - 1]


def test_bench_rest_latency(tmp_path):
    proc, urls = start_serve(tmp_path)
    try:
        u = urlsplit(urls["api"])
        latencies(u.hostname, u.port, True, 200)  # warm up
        kept = latencies(u.hostname, u.port, True, REQUESTS)
        fresh = latencies(u.hostname, u.port, False, REQUESTS // 4)
    finally:
        stop_serve(proc)
    rows = [
        ["GET /api/state, kept-alive: p50 / p99", f"{pct(kept, 50):.2f} / {pct(kept, 99):.2f} ms"],
        ["GET /api/state, new connection: p50 / p99",
         f"{pct(fresh, 50):.2f} / {pct(fresh, 99):.2f} ms"],
    ]  # fmt: skip
    table(f"REST latency, dualhoist serve ({REQUESTS} requests)", ["what", "measured"], rows)
    readme_row(
        "REST GET /api/state on `dualhoist serve`: p50 kept-alive / new connection",
        f"{pct(kept, 50):.2f} / {pct(fresh, 50):.2f} ms",
    )


def test_bench_fuzz_long(tmp_path):
    proc, urls = start_serve(tmp_path)
    try:
        t0 = time.perf_counter()
        errors, sent = server_errors(urls["api"], examples=150)
        dt = time.perf_counter() - t0
    finally:
        stop_serve(proc)
    table("schemathesis, long run", ["requests", "5xx", "time"],
          [[sent, len(errors), f"{dt:.0f} s"]])  # fmt: skip
    readme_row("schemathesis long run on `dualhoist serve`: requests, 5xx",
               f"{sent} requests, {len(errors)} server errors")  # fmt: skip
    assert errors == [], "\n".join(errors[:10])
