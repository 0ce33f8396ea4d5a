"""Plant speed and accuracy, side by side with MuJoCo on the same crane and move."""

import os
import time

import numpy as np
import pytest
from conftest import best_of, readme_row, table
from reference import dop853_hooks

from plant import nominal, run_batch, run_segments, simulate_move
from plant.moves import BRIDGE, AxisCommand, bcb_steps, segments
from plant.sim import pack_params, rest_state
from shapers import parse_spec

MOVE_S = 60.0  # the whole simulated span: the 1.2 m BCB (about 4.6 s) and its sway


def bridge_move():
    c = nominal()
    cmd = AxisCommand(BRIDGE, *bcb_steps(1.2, 1.0, 0.33))
    seg_t, seg_acc = segments([cmd], MOVE_S)
    return c, seg_t, seg_acc


def test_bench_plant_vs_mujoco():
    """Hook-position error against scipy DOP853 at rtol 1e-12 on the same equations (an
    independent integrator), and CPU time, for our RK4 and MuJoCo's on the same move."""
    c, seg_t, seg_acc = bridge_move()
    P = pack_params(c)
    state = rest_state(c)

    def err(t, h1, h2):
        r1, r2, _ = dop853_hooks(c, seg_t, seg_acc, t)
        return max(np.abs(r1 - h1).max(), np.abs(r2 - h2).max())

    rows = []
    for h in (0.02, 0.01, 0.005):
        tr = run_segments(c, seg_t, seg_acc, h_max=h, params=P, state=state)
        assert tr.t[-1] == pytest.approx(MOVE_S)
        cpu = best_of(lambda h=h: run_segments(c, seg_t, seg_acc, h_max=h, params=P, state=state))
        e = err(tr.t, tr.hook_1, tr.hook_2)
        rows.append([f"dualhoist RK4 h={h * 1e3:g} ms", f"{cpu * 1e3:.1f}", f"{e:.1e}", tr.steps])
        if h == 0.01:
            readme_row(
                "60 s nominal bridge move (1.2 m BCB), dualhoist RK4 10 ms steps",
                f"{cpu * 1e3:.1f} ms CPU, hook error {e:.1e} m vs DOP853 rtol 1e-12",
            )
    try:
        import mujoco  # noqa: F401
        from mujoco_crane import simulate_bridge_move
    except ImportError:
        mujoco = None
    mj_what = "same move, MuJoCo RK4 1 ms (mujoco.rollout, connect equality)"
    for dt in (0.005, 0.002, 0.001):
        if mujoco is None:
            rows.append([f"MuJoCo RK4 dt={dt * 1e3:g} ms", "not installed", "-", "-"])
            continue
        cpu = best_of(lambda dt=dt: simulate_bridge_move(c, seg_t, seg_acc[:, 0], dt), repeat=3)
        t, h1, h2 = simulate_bridge_move(c, seg_t, seg_acc[:, 0], dt)
        e = err(t, h1, h2)
        rows.append([f"MuJoCo RK4 dt={dt * 1e3:g} ms (rollout)", f"{cpu * 1e3:.1f}", f"{e:.1e}",
                     t.size])  # fmt: skip
        if dt == 0.001:
            readme_row(mj_what, f"{cpu * 1e3:.0f} ms CPU, hook error {e:.1e} m")
    if mujoco is None:
        readme_row(mj_what, "not installed (pip install -e '.[bench]')")
    table(
        f"{MOVE_S:g} s of the nominal bridge move (1.2 m BCB): hook-position error vs "
        "scipy DOP853 (rtol = atol = 1e-12, same equations)",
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
    readme_row(
        "20 distances x (unshaped, shaped) sweep of 60 s moves",
        f"{t_par:.2f} s on {os.cpu_count()} threads ({t_serial:.2f} s serial)",
    )
    table(
        "sweep: 20 bridge distances x (unshaped, shaped), 60 s each",
        ["mode", "wall s", "moves"],
        [
            ["serial", f"{t_serial:.3f}", len(tasks)],
            [f"run_batch ({os.cpu_count()} threads)", f"{t_par:.3f}", len(tasks)],
        ],
    )
