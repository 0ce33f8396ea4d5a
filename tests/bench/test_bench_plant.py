"""Plant speed and accuracy, side by side with MuJoCo on the same crane and move."""

import os
import time

import numpy as np
import pytest
from conftest import best_of, table
from scipy.interpolate import CubicSpline

from plant import nominal, run_batch, run_segments, simulate_move
from plant.moves import BRIDGE, AxisCommand, bcb_steps, segments
from plant.sim import pack_params, rest_state
from shapers import parse_spec


def bridge_move():
    c = nominal()
    cmd = AxisCommand(BRIDGE, *bcb_steps(1.2, 1.0, 0.33))
    seg_t, seg_acc = segments([cmd], cmd.end + 60.0)
    return c, seg_t, seg_acc


def test_bench_plant_vs_mujoco():
    c, seg_t, seg_acc = bridge_move()
    P = pack_params(c)
    state = rest_state(c)
    ref = run_segments(c, seg_t, seg_acc, h_max=0.0005, params=P, state=state)
    s1, s2 = CubicSpline(ref.t, ref.hook_1), CubicSpline(ref.t, ref.hook_2)

    def err(t, h1, h2):
        return max(np.abs(s1(t) - h1).max(), np.abs(s2(t) - h2).max())

    rows = []
    for h in (0.02, 0.01, 0.005):
        tr = run_segments(c, seg_t, seg_acc, h_max=h, params=P, state=state)
        cpu = best_of(lambda h=h: run_segments(c, seg_t, seg_acc, h_max=h, params=P, state=state))
        rows.append(
            [
                f"dualhoist RK4 h={h * 1e3:g} ms",
                f"{cpu * 1e3:.1f}",
                f"{err(tr.t, tr.hook_1, tr.hook_2):.1e}",
                tr.steps,
            ]
        )
    try:
        import mujoco  # noqa: F401
        from mujoco_crane import build, simulate_bridge_move
    except ImportError:
        pytest.skip("MuJoCo not installed: pip install -e '.[bench]'")
    for dt in (0.005, 0.002, 0.001):
        t0 = time.process_time()
        t, h1, h2 = simulate_bridge_move(c, seg_t, seg_acc[:, 0], dt)
        cpu = time.process_time() - t0
        model, data = build(c, dt)
        import mujoco as mj

        n = t.size - 1
        t0 = time.process_time()
        for _ in range(n):
            mj.mj_step(model, data)
        step_only = time.process_time() - t0
        rows.append(
            [
                f"MuJoCo RK4 dt={dt * 1e3:g} ms (mj_step only {step_only * 1e3:.0f} ms)",
                f"{cpu * 1e3:.1f}",
                f"{err(t, h1, h2):.1e}",
                n,
            ]
        )
    table(
        "60 s nominal bridge move (1.2 m BCB), hook-position error vs dualhoist h=0.5 ms",
        ["engine", "CPU ms", "max error m", "steps"],
        rows,
    )


def test_bench_sweep():
    c = nominal()
    zv = parse_spec("zv:0.384*zv:0.454*zv:0.796")
    shaper = (zv.times, zv.amplitudes)
    tasks = [(d, s) for d in np.linspace(0.1, 2.0, 20) for s in (None, shaper)]
    simulate_move(c, bridge=0.5)  # warm-up

    def one(task):
        d, s = task
        return simulate_move(c, bridge=d, bridge_shaper=s).residual_pp_m["hook2"]["x"]

    t0 = time.perf_counter()
    serial = [one(t) for t in tasks]
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    par = run_batch(one, tasks)
    t_par = time.perf_counter() - t0
    assert par == serial
    table(
        "sweep: 20 bridge distances x (unshaped, shaped), 60 s each",
        ["mode", "wall s", "moves"],
        [
            ["serial", f"{t_serial:.3f}", len(tasks)],
            [f"run_batch ({os.cpu_count()} threads)", f"{t_par:.3f}", len(tasks)],
        ],
    )
