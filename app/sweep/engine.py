"""Run a sweep's rows on Dask distributed: an in-process LocalCluster on every core by
default, or an existing cluster (`--scheduler tcp://host:8786`). Rows go in chunks (one
task = many moves, so per-task overhead stays small) and come back as they finish, to
a callback that writes them out: nothing waits for the whole sweep."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import Future

from app.sweep.rows import run_chunk

CHUNKS_PER_WORKER = 4  # enough to balance the load, few enough to keep overhead low
MAX_CHUNK = 500
# Whether a cluster pays, from what this sweep's own points cost here (issue 34): a
# LocalCluster costs CLUSTER_START_S to start (`make bench`: 1.8-2.5 s, and the workers'
# first kernel load) and then runs W workers at CLUSTER_EFFICIENCY of W times serial
# (`make bench` past 800 moves: 1.5-1.6x on 2 with Dask's monitors on, 1.77x with
# them off), so the rest of a sweep goes to it only
# when rest > start + rest / (W x efficiency).
CLUSTER_START_S = 2.5
CLUSTER_EFFICIENCY = 0.75
PROBE_POINTS = 3  # run here first; the first pays the kernel's load, so it is not timed
# A sweep's workers run one long task at a time and nobody reads their dashboards. Dask's
# defaults sample each task's stack every 10 ms, watch the GIL every 1 ms and tick every
# 20 ms; off or slower, the main process spent 0.2 s of CPU on 600 moves, not 0.6 s
# (`make bench`: the 2-worker marginal beside half the serial cost).
QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.tick.interval": "200ms",
}


def cluster_pays(rest_s: float, workers: int) -> bool:
    """True when `rest_s` seconds of serial work finish sooner on a new LocalCluster of
    `workers` workers than here (never with one worker)."""
    speedup = workers * CLUSTER_EFFICIENCY
    return speedup > 1 and rest_s > CLUSTER_START_S / (1 - 1 / speedup)


def chunks(items: list, workers: int, size: int | None = None) -> list[list]:
    n = len(items)
    size = size or max(1, min(MAX_CHUNK, math.ceil(n / (workers * CHUNKS_PER_WORKER))))
    return [items[i : i + size] for i in range(0, n, size)]


class Engine:
    """Where sweeps run, kept open across many of them (the report runs several on one
    cluster: starting a LocalCluster costs about 2 s). With no scheduler and no worker
    count given, a sweep runs its first PROBE_POINTS here and times them; the rest goes
    to a LocalCluster only if its estimated cost makes one pay (`cluster_pays`), so no
    sweep runs slower than it would serially. Once started, the cluster takes every
    later sweep. `workers` asks for the cluster outright; `in_process` keeps all here."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 in_process: bool = False) -> None:  # fmt: skip
        self.scheduler, self.workers, self.in_process = scheduler, workers, in_process
        self._client = None
        self._cluster = None

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def _connect(self):
        if self._client is not None:
            return self._client
        import dask
        from dask.distributed import Client, LocalCluster

        if self.scheduler is None:
            n = self.workers or os.cpu_count() or 1
            # the scheduler and each worker's nanny copy the config as they start, so it
            # is set for the start only (a Client sets config of its own: kept apart)
            with dask.config.set(QUIET_CLUSTER):
                self._cluster = LocalCluster(n_workers=n, threads_per_worker=1,
                                             processes=True, dashboard_address=None,
                                             silence_logs=40)  # fmt: skip
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=5)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"--scheduler: cannot reach {self.scheduler} ({exc})") from None
        return self._client

    def submit(self, fn: Callable, *args: object) -> Future:
        """fn(*args) where this engine's sweeps run: on its cluster (started for it when
        the engine was given workers or a scheduler), or here, at once."""
        if self.in_process or self._decide():
            done: Future = Future()
            try:
                done.set_result(fn(*args))
            except Exception as exc:  # noqa: BLE001 - raised again by .result(), as Dask does
                done.set_exception(exc)
            return done
        return self._connect().submit(fn, *args, pure=False)

    def _decide(self) -> bool:
        """True while the engine chooses by cost: no scheduler, no worker count, and
        no cluster started yet (once one runs, it is the cheaper place)."""
        return self.scheduler is None and self.workers is None and self._client is None

    def _probe(self, items: list, here: Callable[[list], None]) -> bool:
        """Run the first PROBE_POINTS here, one at a time, and say whether the rest
        would finish sooner on a new cluster (the median of the timed ones per point)."""
        per = []
        for k, item in enumerate(items[:PROBE_POINTS]):
            t = time.perf_counter()
            here([item])
            if k > 0:  # the first point pays the kernel's load and the caches: not timed
                per.append(time.perf_counter() - t)
        rest = len(items) - PROBE_POINTS
        return rest > 0 and cluster_pays(rest * sorted(per)[len(per) // 2], os.cpu_count() or 1)

    def run(
        self,
        settings: object,
        points: list,
        on_rows: Callable[[list[dict]], None],
        task: Callable[[object, list], list[dict]] = run_chunk,
        chunk: int | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> dict:
        """task(settings, chunk of (index, point)) over every point, rows handed to on_rows
        as chunks finish; returns where it ran."""
        items = list(enumerate(points))
        total = len(items)
        t0 = time.perf_counter()
        done = 0

        def here(part: list) -> None:
            nonlocal done
            rows = task(settings, part)
            on_rows(rows)
            done += len(rows)
            if progress:
                progress(done, total)

        on_cluster = self.scheduler is not None or not self.in_process
        if on_cluster and self._decide():
            on_cluster = self._probe(items, here)
            items = items[PROBE_POINTS:]  # the rest, here or on the cluster
        ran_here = done
        if not on_cluster:
            parts = chunks(items, 1, chunk) if items else []
            for part in parts:  # in chunks: the progress and the file grow as they go
                here(part)
            return {"scheduler": "in-process", "workers": 1, "tasks": len(parts) + ran_here,
                    "ran_here": done, "elapsed_s": time.perf_counter() - t0}  # fmt: skip
        from dask.distributed import as_completed

        client = self._connect()
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        parts = chunks(items, n_workers, chunk)
        futures = client.map(task, [settings] * len(parts), parts, pure=False)
        for fut in as_completed(futures):
            rows = fut.result()
            fut.release()  # the worker may drop it: results stream, they do not pile up
            on_rows(rows)
            done += len(rows)
            if progress:
                progress(done, total)
        where = client.scheduler.address if self.scheduler else "LocalCluster"
        return {"scheduler": where, "workers": n_workers, "tasks": len(parts),
                "ran_here": ran_here, "elapsed_s": time.perf_counter() - t0}  # fmt: skip


def run_sweep(
    settings: object,
    points: list[dict],
    on_rows: Callable[[list[dict]], None],
    scheduler: str | None = None,
    workers: int | None = None,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    task: Callable[[object, list], list[dict]] = run_chunk,
    in_process: bool = False,
) -> dict:
    """One sweep on an engine of its own (see Engine.run)."""
    with Engine(scheduler, workers, in_process) as engine:
        return engine.run(settings, points, on_rows, task, chunk, progress)
