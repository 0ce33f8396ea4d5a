"""Identification benchmarks (issue 15).

- The thesis' camera faults on the crane's own records: noise peak 4 deg and 15 dropouts,
  100 seeds of the whole procedure. Success: exactly the three bridge modes, each within
  1 % of the modal analysis. Calibration: how often the true frequency lies within 2 sd;
  "true" is the frequency in the noise-free record (scipy curve_fit, independent of our
  estimator), since a 5 deg swing runs about 0.04 % slower than the linear model.
- The first, unshaped run alone at 20 dB: both hooks together, and hook 1 alone.
- Pure noise: how often a mode is reported where there is none.
- A synthetic sum of sinusoids (the old bench): FFT vs parametric.
- The CLI as users run it, with one BLAS thread and with the library default, idle and
  under load (two busy processes), wall time.
"""

import multiprocessing
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from conftest import readme_row, table

from app.sysid.camera import Camera
from app.sysid.estimators import damped_sinusoids, fft_peaks

F = [0.38, 0.45, 0.79]
SEEDS = 100


def _pool() -> ProcessPoolExecutor:
    # one BLAS thread per worker: two workers on two cores, no oversubscription
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    return ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"))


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
    with _pool() as pool:
        results = list(pool.map(one_seed, range(SEEDS)))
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
        "modal estimators, 100 synthetic records (sum of 3 sinusoids, 20 dB, 15 dropouts):"
        " all 3 modes within 1 %",
        f"parametric {hits['parametric']}, FFT {hits['fft']}",
    )
    table(
        "100 seeds, 20 dB, 15 dropouts: all three within 1 %, median error per mode",
        ["estimator", "all 3 < 1 %", "0.38 Hz", "0.45 Hz", "0.79 Hz", "time/record"],
        rows,
    )


def _bridge_modes() -> list[float]:
    from plant import modes, nominal

    return [m.frequency_hz for m in modes(nominal())
            if max(abs(m.shape["phi_1"]), abs(m.shape["phi_2"])) > 0.1]  # fmt: skip


def _noise_free_frequencies() -> list[float]:
    """The three frequencies in the noise-free first record, by scipy's curve_fit on a
    sum of sinusoids (both hooks, one frequency set): the record's own truth."""
    from scipy.optimize import curve_fit

    from app.sysid.procedure import reference_record
    from plant import nominal

    t, z1, z2 = reference_record(nominal(), "bridge", None, 60.0, Camera())
    tt = t - t[0]

    def model(_, *p):
        out = []
        for j in range(2):
            q = p[3 + 7 * j : 10 + 7 * j]
            out.append(q[0] + sum(q[1 + 2 * k] * np.cos(2 * np.pi * p[k] * tt)
                                  + q[2 + 2 * k] * np.sin(2 * np.pi * p[k] * tt)
                                  for k in range(3)))  # fmt: skip
        return np.concatenate(out)

    p, _ = curve_fit(model, tt, np.concatenate([z1, z2]), p0=[*_bridge_modes(), *[0.0] * 14])
    return sorted(p[:3])


def thesis_seed(seed: int) -> dict:
    from app.sysid.procedure import identify_frequencies
    from plant import nominal

    t0 = time.perf_counter()
    ident = identify_frequencies(nominal(), "bridge", Camera(noise_peak_deg=4, dropouts=15,
                                                             seed=seed))  # fmt: skip
    return {
        "modes": [(m["frequency_hz"], m["frequency_sd_hz"]) for m in ident.modes],
        "runs": len(ident.iterations),
        "sma_runs": sum(it["kind"] == "confirm" for it in ident.iterations),
        "wall": time.perf_counter() - t0,
    }


def test_bench_thesis_noise_identification():
    ref, truth = _bridge_modes(), _noise_free_frequencies()
    with _pool() as pool:
        res = list(pool.map(thesis_seed, range(SEEDS)))
    ok = spurious = 0
    inside_true, inside_model, hits = np.zeros(3), np.zeros(3), np.zeros(3)
    for r in res:
        fs = [f for f, _ in r["modes"]]
        near = [min(range(len(fs)), key=lambda i: abs(fs[i] - f)) if fs else None for f in ref]
        within = [j is not None and abs(fs[j] - f) / f < 0.01 for j, f in zip(near, ref)]
        extra = [f for f in fs if min(abs(f - g) / g for g in ref) >= 0.01]
        ok += all(within) and not extra and len(fs) == 3
        spurious += bool(extra)
        for k, (j, w) in enumerate(zip(near, within)):
            if w:
                f, sd = r["modes"][j]
                hits[k] += 1
                inside_true[k] += abs(f - truth[k]) <= 2 * sd
                inside_model[k] += abs(f - ref[k]) <= 2 * sd
    cal = inside_true / np.maximum(hits, 1)
    readme_row(
        "identify at the thesis' noise (peak 4 deg, 15 dropouts), 100 seeds: exactly the 3"
        " bridge modes within 1 %; no spurious mode; true frequency within 2 sd",
        f"{ok} %; {SEEDS - spurious} %; " + " / ".join(f"{100 * c:.0f} %" for c in cal),
    )
    table(
        f"thesis noise, {SEEDS} seeds: the whole procedure (median "
        f"{np.median([r['wall'] for r in res]):.2f} s per identification, one core; "
        f"{np.mean([r['runs'] for r in res]):.1f} runs on average, "
        f"{sum(r['sma_runs'] for r in res)} SMA runs in all)",
        [
            "mode",
            "model Hz",
            "noise-free record Hz",
            "found within 1 %",
            "within 2 sd of the record",
            "within 2 sd of the model",
        ],  # fmt: skip
        [
            [
                k + 1,
                f"{ref[k]:.5f}",
                f"{truth[k]:.5f}",
                f"{hits[k]:.0f}",
                f"{100 * cal[k]:.0f} %",
                f"{100 * inside_model[k] / max(hits[k], 1):.0f} %",
            ]
            for k in range(3)
        ],  # fmt: skip
    )
    print(f"all three and nothing else: {ok} / {SEEDS}; with a spurious mode: {spurious}")


def first_run_seed(seed: int) -> dict:
    from app.sysid.modal_fit import fit_modes
    from app.sysid.procedure import reference_record
    from plant import nominal

    ref = _bridge_modes()
    out = {}
    for name, cam in (("20 dB", Camera(snr_db=20, dropouts=15, seed=seed)),
                      ("thesis", Camera(noise_peak_deg=4, dropouts=15, seed=seed))):  # fmt: skip
        t, y1, y2 = reference_record(nominal(), "bridge", None, 60.0, cam)
        for hooks, Y in (("both", np.column_stack([y1, y2])), ("hook 1", y1[:, None])):
            fs = [m.frequency_hz for m in fit_modes(t, Y).modes]
            out[(name, hooks)] = len(fs) == 3 and all(
                min(abs(f - r) / r for f in fs) < 0.01 for r in ref
            )
    return out


def test_bench_first_run_estimator():
    with _pool() as pool:
        res = list(pool.map(first_run_seed, range(SEEDS)))
    rows = [[name, hooks, f"{sum(r[(name, hooks)] for r in res)} %"]
            for name in ("20 dB", "thesis") for hooks in ("both", "hook 1")]  # fmt: skip
    readme_row(
        "identify, the unshaped first run alone, 100 seeds: all 3 bridge modes (and only"
        " they) within 1 %, at 20 dB / at the thesis' noise",
        f"{rows[0][2]} / {rows[2][2]} (hook 1 alone: {rows[1][2]} / {rows[3][2]})",
    )
    table(f"first run only, {SEEDS} seeds, 15 dropouts", ["noise", "hooks", "all 3"], rows)


def pure_noise_seed(seed: int) -> int:
    from app.sysid.modal_fit import fit_modes

    t = np.arange(0, 60, 1 / 30)
    y = [Camera(noise_peak_deg=4, dropouts=15, seed=seed + 7919 * j).measure(t, 0 * t)[1]
         for j in range(2)]  # fmt: skip
    return len(fit_modes(t[: y[0].size], np.column_stack(y)).modes)


def test_bench_pure_noise():
    with _pool() as pool:
        found = list(pool.map(pure_noise_seed, range(200)))
    readme_row(
        "identify, 200 pure-noise records (2 hooks, thesis noise): records with a mode reported",
        f"{sum(f > 0 for f in found)}",
    )


def _busy() -> None:
    while True:
        pass


def _wall(args: list[str], repeat: int = 3) -> float:
    best = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "app.cli", *args], check=True,
                       capture_output=True)  # fmt: skip
        best.append(time.perf_counter() - t0)
    return float(np.median(best))


def test_bench_identify_cli_threads():
    """What users run, wall time (median of 3) with --blas-threads 1 (the default) and 0
    (the library's default threads), idle and beside two busy processes."""
    cmds = {
        "identify (thesis noise)": ["identify", "--noise-peak", "4", "--dropouts", "15"],
        "identify --confirm 1.1 (3 runs)": ["identify", "--confirm", "1.1"],
        "report --quick": ["report", "--quick", "--out", "/tmp/dualhoist-bench-report"],
    }
    rows = []
    for load in (False, True):
        hogs = [multiprocessing.Process(target=_busy, daemon=True) for _ in range(2 * load)]
        for h in hogs:
            h.start()
        try:
            for name, args in cmds.items():
                one = _wall([*args, "--blas-threads", "1"])
                dflt = _wall([*args, "--blas-threads", "0"])
                rows.append([name, "loaded" if load else "idle", f"{one:.2f} s", f"{dflt:.2f} s"])
        finally:
            for h in hogs:
                h.kill()
    r = {(x[0], x[1]): x for x in rows}
    t3 = r[("identify --confirm 1.1 (3 runs)", "idle")]
    loaded = r[("identify (thesis noise)", "loaded")]
    readme_row(
        "`dualhoist identify` wall time, 3 runs: one BLAS thread / library default"
        " (thesis noise beside two busy processes)",
        f"{t3[2]} / {t3[3]} ({loaded[2]} / {loaded[3]})",
    )
    rep = r[("report --quick", "idle")]
    readme_row("`dualhoist report --quick` wall time: one BLAS thread / library default",
               f"{rep[2]} / {rep[3]}")  # fmt: skip
    table("CLI wall time", ["command", "machine", "--blas-threads 1", "0 (default)"], rows)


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
