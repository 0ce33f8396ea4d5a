"""Estimators on a thesis-like record over 100 seeds: 0.38 / 0.45 / 0.79 Hz, the third
10x smaller, 60 s, about 20 dB SNR, 15 dropouts. How often all three are within 1 %."""

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from conftest import readme_row, table

from app.sysid.camera import Camera
from app.sysid.estimators import damped_sinusoids, fft_peaks

F = [0.38, 0.45, 0.79]


def one_seed(seed: int) -> dict:
    t = np.arange(0, 60, 0.005)
    x = sum(
        a * np.exp(-0.01 * 2 * np.pi * f * t) * np.cos(2 * np.pi * f * t + i)
        for i, (f, a) in enumerate(zip(F, (1.0, 0.8, 0.1)))
    )
    ts, y = Camera(snr_db=20, dropouts=15, seed=seed).measure(t, x)
    out = {}
    for name, fn in (("fft", fft_peaks), ("parametric", damped_sinusoids)):
        t0 = time.perf_counter()
        est = [e.frequency_hz for e in fn(ts, y)]
        out[name] = (
            [min(abs(g - f) / f for g in est) if est else 1.0 for f in F],
            time.perf_counter() - t0,
        )
    return out


def test_bench_sysid_estimators():
    # one BLAS thread per worker: two workers on two cores, no oversubscription
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    ctx = multiprocessing.get_context("spawn")  # children read the variables at start
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        results = list(pool.map(one_seed, range(100)))
    rows = []
    for name in ("fft", "parametric"):
        errs = np.array([r[name][0] for r in results])
        secs = np.array([r[name][1] for r in results])
        hit = np.mean(np.all(errs < 0.01, axis=1))
        med = np.median(errs, axis=0)
        rows.append(
            [
                name,
                f"{100 * hit:.0f} %",
                *[f"{100 * m:.3f} %" for m in med],
                f"{1e3 * np.median(secs):.0f} ms",
            ]
        )
    hits = {r[0]: r[1] for r in rows}
    readme_row(
        "modal estimators, 100 noisy records with dropouts: all 3 modes within 1 %",
        f"parametric {hits['parametric']}, FFT {hits['fft']}",
    )
    table(
        "100 seeds, 20 dB, 15 dropouts: all three within 1 %, median error per mode",
        ["estimator", "all 3 < 1 %", "0.38 Hz", "0.45 Hz", "0.79 Hz", "time/record"],
        rows,
    )


def test_bench_live_identification():
    """The Identify tab's procedure on the live runtime (physics thread running) at each
    speed: wall time of a whole bridge identification (40 s records), the simulated
    seconds per wall second it really got, physics-thread CPU share and overruns."""
    from app.live.runtime import Runtime
    from app.sysid.live import LiveIdentification, LiveSettings

    rows = []
    for speed in (4.0, 8.0, 16.0):
        rt = Runtime()
        rt.start()
        try:
            run = LiveIdentification(rt, LiveSettings(record_s=40.0, speed=speed))
            w0, s0 = time.perf_counter(), rt.sim_time
            run.start()
            run.join()
            wall = time.perf_counter() - w0
            got = (rt.sim_time - s0) / wall
            cpu = rt.cpu_share
        finally:
            rt.stop()
        rows.append(
            [
                f"{speed:g}x",
                run.state,
                len(run.records),
                f"{wall:.1f} s",
                f"{got:.1f}",
                f"{100 * cpu:.0f} %",
                rt.overruns,
                ", ".join(f"{m['frequency_hz']:.4f}" for m in run.ident.modes),
            ]
        )
    t0 = time.perf_counter()
    rt = Runtime()
    LiveIdentification(rt, LiveSettings(record_s=40.0)).run()
    rows.append(["headless", "done", "-", f"{time.perf_counter() - t0:.1f} s", "-", "-", "-", ""])
    readme_row(
        "Identify tab procedure on the live runtime (bridge, 40 s records): wall time at "
        "4x / 8x / 16x, headless",
        " / ".join(r[3] for r in rows[:3])
        + f", {rows[3][3]} (physics thread "
        + " / ".join(r[5] for r in rows[:3])
        + " of a core)",
    )
    table(
        "live identification, bridge, 2 m moves, 40 s records",
        ["speed", "state", "runs", "wall", "sim s / wall s", "physics CPU", "overruns", "Hz"],
        rows,
    )
