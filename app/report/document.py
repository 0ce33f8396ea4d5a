"""`dualhoist report`: the thesis' chapter-4 analyses regenerated from the model.

Writes PNG figures, CSV data and summary.md into --out: residual amplitude vs move
distance (trolley and bridge, unshaped and shaped, undamped and damped), L-shaped moves,
modal coupling after single-mode releases, modes vs payload mass / width / width ratio
(modal analysis beside the identification procedure), mode shapes, and moves made while
hoisting (unshaped, fixed ZV, length-scheduled follow). --quick uses
coarser grids and shorter records.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt
from app.figures.report import shaper_factors, time_responses  # noqa: E402
from app.report.common import sweep, write_csv  # noqa: E402
from app.report.drawings import Drawings
from app.report.hoisting import residual_while_hoisting, schedule_figure  # noqa: E402
from app.report.html import write_html  # noqa: E402
from app.report.modes import modes_vs_parameters  # noqa: E402
from app.report.moves import l_shaped, residual_vs_distance  # noqa: E402
from app.report.sweeptime import sweep_time  # noqa: E402
from app.report.tasks import coupling_rows  # noqa: E402
from app.report.thesis import thesis_table  # noqa: E402
from app.sweep.engine import Engine  # noqa: E402
from plant import modes, nominal  # noqa: E402
from plant.modal import modal_basis  # noqa: E402

COUPLING_CASES = (("equal cables", 1.5, 1.5), ("unequal cables", 1.5, 1.0))  # thesis, m
RELEASE_DEG = 3.0  # the largest hook angle at release: where coupling would show


def modal_coupling(out: Path, quick: bool, engine: Engine, drawings: Drawings) -> dict:
    """Thesis: released in one linear mode, the crane stays in it. Each mode released
    with its largest hook angle at RELEASE_DEG, equal and unequal (1.5 / 1.0 m) cables,
    300 s; the largest other modal coordinate over the released one's."""
    T = 100.0 if quick else 300.0
    cases = []
    for label, l1, l2 in COUPLING_CASES:
        c = nominal().replace(cable_length_1=l1, cable_length_2=l2)
        freqs, _ = modal_basis(c)
        cases += [(label, l1, l2, c, k, float(freqs[k])) for k in range(4)]
    points = [{"config": c.to_dict(), "mode": k, "release_deg": RELEASE_DEG, "duration": T}
              for *_, c, k, _ in cases]  # fmt: skip
    done = sweep(engine, "modal coupling", coupling_rows, points, per_chunk=1)
    rows = [[label, l1, l2, RELEASE_DEG, k + 1, f, r["ratio"]]
            for (label, l1, l2, _, k, f), r in zip(cases, done)]  # fmt: skip
    write_csv(out / "modal_coupling.csv",
              ["case", "cable_length_1_m", "cable_length_2_m", "release_deg", "mode",
               "frequency_hz", "max_other_over_own"], rows)  # fmt: skip
    released = [(r["t"], r["eta"]) for r in (done[0], done[4])]  # mode 1, each case
    drawings.draw("modal_coupling", draw_modal_coupling, released, name="modal_coupling.png")
    return {"max_coupling": max(r[6] for r in rows)}


def draw_modal_coupling(path: Path, released: list[tuple]) -> None:
    """The modal coordinates after mode 1's release, each case (data in, PNG at path)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.5), constrained_layout=True)
    for ax, (label, l1, l2), (t, eta) in zip(axes, COUPLING_CASES, released):
        for k in range(4):
            ax.plot(t, eta[:, k], lw=0.8, label=f"mode {k + 1}")
        ax.set(
            xlabel="time (s)",
            ylabel="modal coordinate (kg^0.5 m)",
            title=f"{label} ({l1:g} / {l2:g} m): mode 1 released at {RELEASE_DEG:g} deg",
        )
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def mode_shapes(out: Path, drawings: Drawings) -> list[list]:
    rows = [
        [
            i + 1,
            m.frequency_hz,
            m.shape["phi_1"],
            m.shape["phi_2"],
            m.shape["theta_1"],
            m.shape["gamma"],
            m.shape["psi"],
        ]
        for i, m in enumerate(modes(nominal()))
    ]
    write_csv(
        out / "mode_shapes.csv",
        ["mode", "frequency_hz", "phi_1", "phi_2", "theta_1", "gamma", "psi"],
        rows,
    )
    drawings.draw("mode_shapes", draw_mode_shapes, rows, name="mode_shapes.png")
    return rows


def draw_mode_shapes(path: Path, rows: list[list]) -> None:
    """Each mode's hook angles, nominal crane (data in, PNG at path)."""
    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r[2] for r in rows], 0.4, label="phi_1")
    ax.bar(x + 0.2, [r[3] for r in rows], 0.4, label="phi_2")
    ax.set_xticks(x, [f"{r[1]:.3f} Hz" for r in rows])
    ax.set(ylabel="shape (largest hook angle = 1)", title="mode shapes, nominal crane")
    ax.legend()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def build_report(
    out_dir: str | Path, quick: bool = False, scheduler: str | None = None,
    workers: int | None = None,
) -> dict:  # fmt: skip
    """Every section's sweep runs on one sweep engine: a LocalCluster on every core by
    default, or the Dask cluster at `scheduler`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cores = os.cpu_count() or 1
    # the report as a whole pays for a cluster (tens of seconds of work); one core: here
    local = scheduler is None and (workers or cores) == 1
    with Engine(scheduler, workers or cores, in_process=local) as engine:
        drawings = Drawings(engine, out)
        # the figures that need no sweep first: the workers draw them while the
        # sections below build their points
        drawings.draw("time", time_responses, name="time_responses.png")
        drawings.draw("shaper_factors", shaper_factors, name="shaper_factors.png")
        drawings.draw("sweep_time", sweep_time)
        drawings.draw("schedule", schedule_figure, name="hoisting_schedule.png")
        res = {
            "residual": residual_vs_distance(out, quick, engine, drawings),
            "l_shaped": l_shaped(out, quick, engine, drawings),
            "coupling": modal_coupling(out, quick, engine, drawings),
            "modes": modes_vs_parameters(out, quick, engine, drawings),
        }
        res["hoisting"] = residual_while_hoisting(
            out, quick, lambda label, task, points: sweep(engine, label, task, points), drawings
        )
        shapes = mode_shapes(out, drawings)
        drawn = drawings.finish()
    res["time_hooks"], res["sweep_time"] = drawn["time"], drawn["sweep_time"]
    res["shaper_factors"] = drawn["shaper_factors"]
    res["elapsed_s"] = time.perf_counter() - t0
    lines = [
        "# dualhoist report: thesis chapter 4 from the model",
        "",
        f"{'quick' if quick else 'full'} run, {res['elapsed_s']:.0f} s.",
        "",
        "## Residual amplitude vs move distance (bridge, undamped, hook 2)",
        f"- unshaped: up to {1e3 * res['residual']['bridge_unshaped_max_m']:.1f} mm p-p",
        "- shaped (convolved ZV over the bridge modes): up to "
        f"{1e3 * res['residual']['bridge_shaped_max_m']:.2f} mm p-p",
        "",
        "## L-shaped moves: RA_total mean +/- SD over the grid",
    ]
    for k in ("unshaped_hook1", "unshaped_hook2", "shaped_hook1", "shaped_hook2"):
        m, s = res["l_shaped"][k]
        lines.append(f"- {k}: {1e3 * m:.1f} +/- {1e3 * s:.1f} mm")
    lines.append(f"- shaped with {res['l_shaped']['shaper']}")
    lines += [
        "",
        "## Modal coupling",
        "- largest other-mode amplitude after a single-mode release: "
        f"{100 * res['coupling']['max_coupling']:.2f} % of the released mode",
        "",
        "## Modes vs parameters",
        f"- identification at {res['modes']['identified_points']} points; "
        "largest difference from the modal analysis: "
        + (
            "-"
            if res["modes"]["max_identification_error"] is None
            else f"{100 * res['modes']['max_identification_error']:.2f} %"
        ),
        "- per-impulse amplitudes identified with SMA shapers vs the linear model "
        "(modes over 0.05 deg): largest difference "
        + (
            "-"
            if res["modes"]["max_amplitude_error"] is None
            else f"{100 * res['modes']['max_amplitude_error']:.1f} %"
        ),
        "",
        "| parameter | kg | value | mode | model Hz | identified Hz | error | per impulse, "
        "model (deg, hook 1 / 2) | identified |",
        "|---|---|---|---|---|---|---|---|---|",
        *res["modes"]["table"],
        "",
        "## Moves while hoisting from 1.5 m (residual_while_hoisting.png)",
        "- trolley: the residual with follow (the length-scheduled ZV) in percent of the "
        "residual with a ZV fixed at 1.5 m, at the worst final length: "
        + (
            "-"
            if res["hoisting"]["trolley_follow_over_fixed_max"] is None
            else f"{100 * res['hoisting']['trolley_follow_over_fixed_max']:.0f} %"
        ),
        "- how the impulses are timed: hoisting_schedule.png",
        "",
        "## Swept-sine test time at ISO 7626-2's maximum rates (Fig. 1.6, sweep_time.png)",
        f"- over 0.3-1.5 Hz, modes at 0.3-1.5 Hz with zeta 0.01-0.1: "
        f"{res['sweep_time']['shortest_min']:.1f} min to "
        f"{res['sweep_time']['longest_min'] / 60:.1f} h; ISSI's three 40 s records: 2 min",
        "",
        "## Mode shapes (nominal)",
        "",
        "| mode | f (Hz) | phi_1 | phi_2 | theta_1 | gamma | psi |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r[0]} | {r[1]:.4f} | {r[2]:+.3f} | {r[3]:+.3f} | {r[4]:+.3f} | {r[5]:+.3f} "
        f"| {r[6]:+.3f} |"
        for r in shapes
    ]
    lines += ["", "## The thesis beside ours", "", *thesis_table(res)]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    write_html(out)
    return res
