"""Issue 34: one BLAS thread in every compute child: the design service's children (the
server's SI, SMA and robustness work) and the sweep engine's LocalCluster workers, which
also run unwatched."""

from __future__ import annotations

from threadpoolctl import threadpool_info


def blas_threads(info: list[dict]) -> set[int]:
    return {lib["num_threads"] for lib in info if lib["user_api"] == "blas"}


def test_a_design_child_runs_on_one_blas_thread():
    from app.design.jobs import DesignRunner

    here = blas_threads(threadpool_info())
    child = blas_threads(DesignRunner(budget_s=60, workers=1).call(threadpool_info, wait=True))
    assert child == {1}, child
    assert here, "numpy's BLAS is loaded here too"  # the check reads a real library


def monitors() -> tuple:
    """What a worker watches itself with, read where it runs."""
    import dask

    get = dask.config.get
    return get("distributed.worker.profile.enabled"), get("distributed.admin.tick.interval")


def test_the_sweep_workers_run_on_one_blas_thread_and_unwatched():
    """And without Dask's per-task profiler (a stack sample every 10 ms) or its 20 ms
    tick: the CPU those cost made the 2-worker marginal 1.26x half the serial cost."""
    import dask

    from app.sweep.engine import Engine

    with Engine(workers=2) as engine:  # the engine's own cluster, through its face
        seen = [engine.submit(threadpool_info).result() for _ in range(4)]
        watched = {engine.submit(monitors).result() for _ in range(4)}
    for info in seen:
        assert blas_threads(info) == {1}, info
    assert watched == {(False, "200ms")}, watched
    # the setting was the cluster's own: this process keeps Dask's defaults
    assert dask.config.get("distributed.worker.profile.enabled") is True
