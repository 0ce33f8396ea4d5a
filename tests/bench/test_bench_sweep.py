"""Sweep throughput (issue 16): moves per second serial, on the thread pool, and on a
2-worker LocalCluster; the cluster's per-task overhead; and from those figures the
projection for a 10^6-move map on 100 workers of this kind."""

import statistics
import time

import numpy as np
from conftest import readme_row, table

from app.move_run import MoveSettings
from app.sweep.engine import run_sweep
from app.sweep.rows import SweepSettings, run_chunk, run_row
from plant import run_batch

SETTINGS = SweepSettings("nominal", {}, MoveSettings(bridge=1.2, duration=60.0))


_fresh = iter(range(10_000))


def points(n: int) -> list[dict]:
    """n payload masses no earlier measurement used: nothing is cached for them, as in
    a user's sweep."""
    k = next(_fresh)
    return [{"payload_mass": float(m) + 1e-4 * k} for m in np.linspace(5.0, 80.0, n)]


def cluster_s(n: int, chunk: int | None = None) -> float:
    rows: list = []
    pts = points(n)
    t0 = time.perf_counter()
    run_sweep(SETTINGS, pts, rows.extend, workers=2, chunk=chunk)
    assert len(rows) == n and all(r["status"] == "ok" for r in rows)
    return time.perf_counter() - t0


def test_bench_sweep_throughput():
    n = 256
    run_chunk(SETTINGS, list(enumerate(points(4))))  # compile and warm the kernel
    pts = points(n)
    t0 = time.perf_counter()
    run_chunk(SETTINGS, list(enumerate(pts)))
    serial = n / (time.perf_counter() - t0)
    pts = points(n)
    t0 = time.perf_counter()
    run_batch(lambda ip: run_row(SETTINGS, ip[1], ip[0]), list(enumerate(pts)), workers=2)
    threads = n / (time.perf_counter() - t0)
    # a LocalCluster pays its start once: two sizes separate start-up from throughput
    small, large = cluster_s(64), cluster_s(n)
    per_move = (large - small) / (n - 64)  # wall s per move, 2 workers
    start = small - 64 * per_move
    cluster = 1 / per_move
    # per-task overhead: the same 64 moves as 64 one-move tasks vs 4 chunks
    many = min(cluster_s(64, chunk=1) for _ in range(2))
    few = min(cluster_s(64, chunk=16) for _ in range(2))
    overhead_ms = 1e3 * (many - few) / (64 - 4) * 2  # 2 workers ran tasks side by side
    per_worker = cluster / 2
    proj = 1e6 / (100 * per_worker)
    rows = [
        ["serial (one process)", f"{serial:.0f}"],
        ["thread pool, 2 threads", f"{threads:.0f}"],
        ["LocalCluster, 2 workers (after its start)", f"{cluster:.0f}"],
        ["LocalCluster start-up", f"{start:.1f} s"],
        ["per-task overhead", f"{overhead_ms:.1f} ms"],
    ]
    table("sweep throughput, 60 s bridge moves (moves per second)", ["engine", "moves/s"], rows)
    readme_row(
        "sweep of 60 s moves: moves/s serial / thread pool / 2-worker LocalCluster;"
        " per-task overhead; LocalCluster start",
        f"{serial:.0f} / {threads:.0f} / {cluster:.0f}; {overhead_ms:.1f} ms; {start:.1f} s",
    )
    readme_row(
        "projection: a 10^6-move map on 100 workers like these (10^6 / (100 x moves/s per"
        " worker), chunks of 500 make the task overhead 1/500 of that per move)",
        f"10^6 / (100 x {per_worker:.0f}) = {proj:.0f} s ({proj / 60:.1f} min)",
    )


def serial_s(n: int) -> float:
    pts = points(n)
    t0 = time.perf_counter()
    run_chunk(SETTINGS, list(enumerate(pts)))
    return time.perf_counter() - t0


def auto_s(n: int) -> tuple[float, str]:
    """A sweep as `dualhoist sweep` runs it without --workers: it decides where."""
    rows: list = []
    t0 = time.perf_counter()
    info = run_sweep(SETTINGS, points(n), rows.extend)
    assert len(rows) == n
    return time.perf_counter() - t0, f"{info['scheduler']} ({info['ran_here']} here)"


def test_bench_sweep_where_it_runs_and_the_marginal_cost():
    """Issue 34: no sweep slower on Dask than serial (the engine decides by its own
    points), and past 800 moves the 2-worker marginal cost beside half the serial one."""
    run_chunk(SETTINGS, list(enumerate(points(4))))  # the kernel loaded here
    rows = []
    for n in (8, 50, 400):
        auto, where = auto_s(n)
        serial = serial_s(n)
        rows.append([n, f"{serial:.2f}", f"{auto:.2f}", where, f"{auto / serial:.2f}"])
    table("a sweep's own choice against serial (wall s)",
          ["moves", "serial", "as dualhoist sweep runs it", "where", "ratio"], rows)  # fmt: skip
    # in turn, three times, each ratio from its own neighbours: this host's speed drifts
    # by a quarter from one second to the next, both alike
    ratios, serials, marginals = [], [], []
    for _ in range(3):
        per_serial = serial_s(300) / 300
        low, high = cluster_s(400), cluster_s(1200)
        serials.append(per_serial)
        marginals.append((high - low) / 800)
        ratios.append(marginals[-1] / (per_serial / 2))
    ratio = statistics.median(ratios)
    per_serial, marginal = statistics.median(serials), statistics.median(marginals)
    table("past 800 moves, 2-worker LocalCluster", ["what", "measured"], [
        ["serial, per move", f"{1e3 * per_serial:.1f} ms"],
        ["2 workers, marginal per move (1200 vs 400 moves)", f"{1e3 * marginal:.1f} ms"],
        ["marginal / (serial / 2), median of 3 in turn", f"{ratio:.2f}"],
    ])  # fmt: skip
    readme_row(
        "sweep engine's own choice vs serial, 8 / 50 / 400 moves (wall s); past 800 moves, "
        "2-worker marginal per move vs serial / 2",
        " / ".join(f"{r[2]} vs {r[1]} ({r[3]})" for r in rows)
        + f"; {1e3 * marginal:.1f} ms vs {1e3 * per_serial / 2:.1f} ms ({ratio:.2f}x, median of"
        f" 3 in turn: {', '.join(f'{r:.2f}' for r in ratios)})",
    )
