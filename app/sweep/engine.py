"""Run a sweep's rows on Dask distributed: an in-process LocalCluster on every core by
default, or an existing cluster (`--scheduler tcp://host:8786`). Rows go in chunks (one
task = many moves, so per-task overhead stays small) and come back as they finish, to
a callback that writes them out: nothing waits for the whole sweep."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

from app.sweep.rows import run_chunk

IN_PROCESS_BELOW = 8  # a tiny sweep runs here: starting a cluster would cost more
CHUNKS_PER_WORKER = 4  # enough to balance the load, few enough to keep overhead low
MAX_CHUNK = 500


def chunks(items: list, workers: int, size: int | None = None) -> list[list]:
    n = len(items)
    size = size or max(1, min(MAX_CHUNK, math.ceil(n / (workers * CHUNKS_PER_WORKER))))
    return [items[i : i + size] for i in range(0, n, size)]


class Engine:
    """Where sweeps run, kept open across many of them (the report runs several on one
    cluster: starting a LocalCluster costs about 2 s). The cluster starts with the first
    sweep that needs it; a tiny sweep, or any with `in_process`, runs here in one chunk."""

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
        from dask.distributed import Client, LocalCluster

        if self.scheduler is None:
            n = self.workers or os.cpu_count() or 1
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                         dashboard_address=None, silence_logs=40)  # fmt: skip
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=5)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"--scheduler: cannot reach {self.scheduler} ({exc})") from None
        return self._client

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
        t0 = time.perf_counter()
        if self.scheduler is None and (self.in_process or len(items) < IN_PROCESS_BELOW):
            rows = task(settings, items)
            on_rows(rows)
            if progress:
                progress(len(rows), len(items))
            return {"scheduler": "in-process", "workers": 1, "tasks": 1,
                    "elapsed_s": time.perf_counter() - t0}  # fmt: skip
        from dask.distributed import as_completed

        client = self._connect()
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        parts = chunks(items, n_workers, chunk)
        futures = client.map(task, [settings] * len(parts), parts, pure=False)
        done = 0
        for fut in as_completed(futures):
            rows = fut.result()
            fut.release()  # the worker may drop it: results stream, they do not pile up
            on_rows(rows)
            done += len(rows)
            if progress:
                progress(done, len(items))
        where = client.scheduler.address if self.scheduler else "LocalCluster"
        return {"scheduler": where, "workers": n_workers, "tasks": len(parts),
                "elapsed_s": time.perf_counter() - t0}  # fmt: skip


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
