"""Shaper costs: sensitivity curve, SI and SMA design."""

import time

import numpy as np
from conftest import best_of, readme_row, table

from shapers import (
    FrequencyRange,
    TargetMode,
    convolve_all,
    residual_vibration,
    si_shaper,
    sma_design,
    ummv_shaper,
    umzv_shaper,
    zvd_shaper,
)


def test_bench_shapers():
    rows = []
    seq27 = convolve_all([zvd_shaper(0.38), zvd_shaper(0.45), zvd_shaper(0.79)])
    assert seq27.n == 27
    f = np.linspace(0, 3, 2000)
    t = best_of(lambda: residual_vibration(seq27, f, 0.05), repeat=50, clock=time.perf_counter)
    rows.append(["sensitivity curve, 2000 pts, 27 impulses", f"{t * 1e3:.3f} ms", ""])
    readme_row("sensitivity curve, 2000 points, 27 impulses", f"{t * 1e3:.2f} ms")
    um = convolve_all([umzv_shaper(0.38), umzv_shaper(0.79), ummv_shaper(0.45)])
    t = best_of(lambda: residual_vibration(um, f), repeat=50, clock=time.perf_counter)
    rows.append(
        [f"sensitivity curve, 2000 pts, {um.n} impulses (SMA guess)", f"{t * 1e3:.3f} ms", ""]
    )
    ranges = [
        FrequencyRange(0.34, 0.42, 0.065, 0.05),
        FrequencyRange(0.42, 0.50, 0.0, 0.05),
        FrequencyRange(0.75, 0.83, 0.03, 0.05),
    ]
    t0 = time.perf_counter()
    s = si_shaper(ranges)
    t_si = time.perf_counter() - t0
    rows.append(
        [
            "SI design, 3 ranges",
            f"{(time.perf_counter() - t0) * 1e3:.0f} ms",
            f"{s.n} impulses, {s.duration:.3f} s",
        ]
    )
    t0 = time.perf_counter()
    r = sma_design([TargetMode(0.38), TargetMode(0.79)], TargetMode(0.45, bound=0.65))
    rows.append(
        [
            "SMA design, Table 2.1 case",
            f"{(time.perf_counter() - t0) * 1e3:.0f} ms",
            f"{r.shaper.n} impulses, {r.shaper.duration:.3f} s "
            f"(guess {r.initial_guess.n}, {r.initial_guess.duration:.3f} s)",
        ]
    )
    t_sma = float(rows[-1][1].split()[0]) / 1e3
    readme_row(
        "SI design, 3 ranges / SMA design (Table 2.1 case)",
        f"{t_si:.2f} s / {t_sma:.2f} s ({s.n} / {r.shaper.n} impulses)",
    )
    table("shapers", ["what", "time", "result"], rows)
