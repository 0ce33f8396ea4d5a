"""`dualhoist report`: the thesis' chapter-4 analyses regenerated from the model.

Writes PNG figures, CSV data and summary.md into --out: residual amplitude vs move
distance (trolley and bridge, unshaped and shaped, undamped and damped), L-shaped moves,
modal coupling after single-mode releases, modes vs payload mass / width / width ratio
(modal analysis beside the identification procedure), mode shapes, and moves made while
hoisting (unshaped, fixed ZV, length-scheduled follow). --quick uses
coarser grids and shorter records.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from app.report_hoisting import residual_while_hoisting, schedule_figure  # noqa: E402
from app.report_tasks import coupling_rows, mode_rows, move_rows  # noqa: E402
from app.sweep.engine import Engine  # noqa: E402
from plant import axis_modes, modes, nominal  # noqa: E402
from plant.modal import modal_basis  # noqa: E402
from shapers import convolve_all, zv_shaper  # noqa: E402


class Progress:
    def __init__(self, label: str, total: int) -> None:
        self.label, self.total, self.done, self.t0 = label, max(total, 1), 0, time.perf_counter()

    def step(self, *_: object) -> None:
        self.at(self.done + 1)

    def at(self, done: int, *_: object) -> None:
        self.done = done
        k = int(30 * self.done / self.total)
        sys.stderr.write(
            f"\r{self.label:<28} [{'#' * k}{'.' * (30 - k)}] {self.done}/{self.total}"
            f" {time.perf_counter() - self.t0:5.1f} s"
        )
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _shaper(c, axis: str) -> list[list[float]]:
    """The convolved ZV over the axis' modes, as a sweep point carries it."""
    ms = axis_modes(c, axis)
    seq = convolve_all([zv_shaper(m.frequency_hz, m.damping_ratio) for m in ms])
    return [seq.times.tolist(), seq.amplitudes.tolist()]


def sweep(engine: Engine, label: str, task, points: list[dict], per_chunk: int = 0) -> list:
    """Run a report sweep on the engine with a progress bar; rows in point order.
    per_chunk 0: chunks small enough for about 40 progress updates."""
    bar = Progress(label, len(points))
    rows: list[dict] = []
    engine.run(None, points, rows.extend, task=task,
               chunk=per_chunk or max(1, len(points) // 40), progress=bar.at)  # fmt: skip
    return sorted(rows, key=lambda r: r["index"])


def residual_vs_distance(out: Path, quick: bool, engine: Engine) -> dict:
    ds = np.round(np.linspace(0.1, 2.0, 8 if quick else 20), 3)
    dur = 30.0 if quick else 60.0
    points = []
    for damping in (False, True):
        c = nominal().replace(damping=damping)
        for axis in ("trolley", "bridge"):
            sh = _shaper(c, axis)
            for shaped in (False, True):
                for d in ds:
                    labels = {
                        "axis": axis,
                        "damping": "damped" if damping else "undamped",
                        "setting": "shaped" if shaped else "unshaped",
                        "d": float(d),
                    }
                    points.append({"config": c.to_dict(), "labels": labels, axis: float(d),
                                   f"{axis}_shaper": sh if shaped else None,
                                   "duration": dur})  # fmt: skip
    rows = [[r["axis"], r["damping"], r["setting"], r["d"], r["hook1"], r["hook2"]]
            for r in sweep(engine, "residual vs distance", move_rows, points)]  # fmt: skip
    _write_csv(
        out / "residual_vs_distance.csv",
        ["axis", "damping", "setting", "distance_m", "hook1_pp_m", "hook2_pp_m"],
        rows,
    )
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True, constrained_layout=True)
    for i, axis in enumerate(("trolley", "bridge")):
        for j, damp in enumerate(("undamped", "damped")):
            ax = axes[i, j]
            for setting, style in (("unshaped", "-"), ("shaped", "--")):
                sel = [r for r in rows if r[0] == axis and r[1] == damp and r[2] == setting]
                x = [r[3] for r in sel]
                ax.plot(x, [r[4] for r in sel], style, color="tab:blue", label=f"hook 1 {setting}")
                ax.plot(x, [r[5] for r in sel], style, color="tab:red", label=f"hook 2 {setting}")
            ax.set(title=f"{axis} moves, {damp}", ylabel="residual p-p (m)")
            ax.grid(alpha=0.3)
    axes[1, 0].set_xlabel("move distance (m)")
    axes[1, 1].set_xlabel("move distance (m)")
    axes[0, 0].legend(fontsize=7)
    fig.savefig(out / "residual_vs_distance.png", dpi=100)
    plt.close(fig)
    un = [r for r in rows if r[0] == "bridge" and r[1] == "undamped" and r[2] == "unshaped"]
    sh = [r for r in rows if r[0] == "bridge" and r[1] == "undamped" and r[2] == "shaped"]
    return {
        "bridge_unshaped_max_m": max(r[5] for r in un),
        "bridge_shaped_max_m": max(r[5] for r in sh),
    }


def l_shaped(out: Path, quick: bool, engine: Engine) -> dict:
    trolley = np.round(np.linspace(0.4, 1.2, 3 if quick else 5), 3)
    bridge = np.round(np.linspace(0.4, 2.0, 4 if quick else 9), 3)
    c = nominal()
    sh_t, sh_b = _shaper(c, "trolley"), _shaper(c, "bridge")
    points = [
        {"config": c.to_dict(), "trolley": float(a), "bridge": float(b), "pause": 0.5,
         "trolley_shaper": sh_t if s else None, "bridge_shaper": sh_b if s else None,
         "duration": 30.0 if quick else 60.0,
         "labels": {"a": float(a), "b": float(b), "setting": "shaped" if s else "unshaped"}}
        for a in trolley for b in bridge for s in (False, True)
    ]  # fmt: skip
    rows = [[r["a"], r["b"], r["setting"], r["hook1"], r["hook2"]]
            for r in sweep(engine, "L-shaped moves", move_rows, points)]  # fmt: skip
    _write_csv(
        out / "l_shaped.csv",
        ["trolley_m", "bridge_m", "setting", "hook1_ra_total_m", "hook2_ra_total_m"],
        rows,
    )
    stats = {}
    for s in ("unshaped", "shaped"):
        for h, k in (("hook1", 3), ("hook2", 4)):
            v = [r[k] for r in rows if r[2] == s]
            stats[f"{s}_{h}"] = (float(np.mean(v)), float(np.std(v, ddof=1)))
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    grid = np.array(
        [
            [r[4] for r in rows if r[0] == a and r[1] == b and r[2] == "unshaped"][0]
            for a in trolley
            for b in bridge
        ]
    ).reshape(len(trolley), len(bridge))
    im = ax.imshow(
        grid, origin="lower", aspect="auto", extent=[bridge[0], bridge[-1], trolley[0], trolley[-1]]
    )
    fig.colorbar(im, label="hook 2 RA_total (m), unshaped")
    ax.set(xlabel="bridge distance (m)", ylabel="trolley distance (m)", title="L-shaped moves")
    fig.savefig(out / "l_shaped.png", dpi=100)
    plt.close(fig)
    return stats


def modal_coupling(out: Path, quick: bool, engine: Engine) -> dict:
    T = 100.0 if quick else 300.0
    cases = []
    for label, changes in (
        ("equal cables", {}),
        ("unequal cables", {"cable_length_1": 1.2, "cable_length_2": 1.6}),
    ):
        c = nominal().replace(**changes)
        freqs, _ = modal_basis(c)
        cases += [(label, c, k, float(freqs[k])) for k in range(4)]
    points = [{"config": c.to_dict(), "mode": k, "amplitude": 0.03, "duration": T}
              for _, c, k, _ in cases]  # fmt: skip
    done = sweep(engine, "modal coupling", coupling_rows, points, per_chunk=1)
    rows = [[label, k + 1, f, r["ratio"]] for (label, _, k, f), r in zip(cases, done)]
    example = (done[0]["t"], done[0]["eta"])
    _write_csv(
        out / "modal_coupling.csv", ["case", "mode", "frequency_hz", "max_other_over_own"], rows
    )
    fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
    t, eta = example
    for k in range(4):
        ax.plot(t, eta[:, k], lw=0.8, label=f"mode {k + 1}")
    ax.set(xlabel="time (s)", ylabel="modal coordinate", title=f"release in mode 1, {T:g} s")
    ax.legend(fontsize=7)
    fig.savefig(out / "modal_coupling.png", dpi=100)
    plt.close(fig)
    return {"max_coupling": max(r[3] for r in rows)}


def modes_vs_parameters(out: Path, quick: bool, engine: Engine) -> dict:
    sweeps = [
        ("payload_mass", 7.0, np.linspace(5, 100, 5 if quick else 12)),
        ("payload_width", 7.0, np.linspace(0.1, 4.0, 4 if quick else 10)),
        ("payload_width", 70.0, np.linspace(0.1, 4.0, 4 if quick else 10)),
        ("width_ratio", 7.0, np.linspace(0.0, 3.3, 4 if quick else 10)),
        ("width_ratio", 70.0, np.linspace(0.0, 3.3, 4 if quick else 10)),
    ]
    cfgs = []
    for name, mass, values in sweeps:
        for v in values:
            base = nominal().replace(payload_mass=mass)
            if name == "payload_mass":
                c = base.replace(payload_mass=float(v))
            elif name == "payload_width":
                c = base.replace(payload_width=float(v))
            else:
                c = (
                    base.replace(payload_shape="trapezoid", payload_width_1=float(v) * 1.2)
                    if v > 0
                    else base
                )
            cfgs.append((name, mass, float(v), c))
    n_id = 1 if quick else 3  # identification at this many points per sweep (ends and middle)
    points = []
    for name, mass, v, c in cfgs:
        vals = [x for (n2, m2, x, _) in cfgs if n2 == name and m2 == mass]
        picks = [vals[-1]] if n_id == 1 else [vals[0], vals[len(vals) // 2], vals[-1]]
        points.append({"config": c.to_dict(), "identify": v in picks,
                       "record_s": 40.0 if quick else 60.0})  # fmt: skip
    done = sweep(engine, "modes vs parameters", mode_rows, points, per_chunk=1)
    rows = [
        [name, mass, v, i + 1, m["modal_hz"], m["identified_hz"], *m["model_deg"][:2],
         *m["identified_deg"], m["damped_hz"], m["damped_zeta"]]
        for (name, mass, v, _), r in zip(cfgs, done) for i, m in enumerate(r["modes"])
    ]  # fmt: skip
    _write_csv(
        out / "modes_vs_parameters.csv",
        [
            "parameter",
            "mass_kg",
            "value",
            "mode",
            "modal_hz",
            "identified_hz",
            "model_hook1_per_impulse_deg",
            "model_hook2_per_impulse_deg",
            "identified_hook1_per_impulse_deg",
            "identified_hook2_per_impulse_deg",
            "damped_modal_hz",
            "damped_zeta",
        ],
        rows,
    )
    fig, axes = plt.subplots(3, 5, figsize=(18, 10), constrained_layout=True, sharex="col")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, (name, mass, _) in enumerate(sweeps):
        sel = [r for r in rows if r[0] == name and r[1] == mass]
        for mode in sorted({r[3] for r in sel}):
            s = [r for r in sel if r[3] == mode]
            col = colors[(mode - 1) % len(colors)]
            x = [r[2] for r in s]
            ax = axes[0, j]
            ax.plot(x, [r[4] for r in s], "-", color=col, label=f"mode {mode} undamped")
            ax.plot(x, [r[10] for r in s], ":", color=col, label=f"mode {mode} damped")
            ax.plot([r[2] for r in s if r[5]], [r[5] for r in s if r[5]], "kx")
            for row, h in ((1, 6), (2, 7)):
                ax = axes[row, j]
                ax.plot(x, [r[h] for r in s], "-", color=col, label=f"mode {mode} model")
                ax.plot([r[2] for r in s if r[h + 2]], [r[h + 2] for r in s if r[h + 2]], "kx")
        axes[0, j].set(ylabel="frequency (Hz)", title=f"{name}, {mass:g} kg")
        axes[1, j].set(ylabel="hook 1 per impulse (deg)")
        axes[2, j].set(ylabel="hook 2 per impulse (deg)", xlabel=name)
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=6)
    axes[1, 0].legend(fontsize=6, title="x: identified", title_fontsize=6)
    fig.savefig(out / "modes_vs_parameters.png", dpi=100)
    plt.close(fig)
    errs = [abs(r[5] - r[4]) / r[4] for r in rows if r[5]]
    amp_errs = [
        abs(r[h + 2] - r[h]) / r[h] for r in rows for h in (6, 7) if r[h + 2] and r[h] > 0.05
    ]
    table = [
        f"| {r[0]} | {r[1]:g} | {r[2]:.3g} | {r[3]} | {r[4]:.4f} | {r[5]:.4f} | "
        f"{100 * (r[5] - r[4]) / r[4]:+.2f} % | {r[6]:.3f} / {r[7]:.3f} | "
        + ("-" if r[8] is None else f"{r[8]:.3f} / {r[9]:.3f}")
        + " |"
        for r in rows
        if r[5]
    ]
    return {
        "table": table,
        "identified_points": len(errs),
        "max_identification_error": max(errs) if errs else None,
        "max_amplitude_error": max(amp_errs) if amp_errs else None,
    }


def mode_shapes(out: Path) -> list[list]:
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
    _write_csv(
        out / "mode_shapes.csv",
        ["mode", "frequency_hz", "phi_1", "phi_2", "theta_1", "gamma", "psi"],
        rows,
    )
    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r[2] for r in rows], 0.4, label="phi_1")
    ax.bar(x + 0.2, [r[3] for r in rows], 0.4, label="phi_2")
    ax.set_xticks(x, [f"{r[1]:.3f} Hz" for r in rows])
    ax.set(ylabel="shape (largest hook angle = 1)", title="mode shapes, nominal crane")
    ax.legend()
    fig.savefig(out / "mode_shapes.png", dpi=100)
    plt.close(fig)
    return rows


def build_report(
    out_dir: str | Path, quick: bool = False, scheduler: str | None = None,
    workers: int | None = None,
) -> dict:  # fmt: skip
    """Every section's sweep runs on one sweep engine: a LocalCluster on every core by
    default, or the Dask cluster at `scheduler`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with Engine(scheduler, workers) as engine:
        res = {
            "residual": residual_vs_distance(out, quick, engine),
            "l_shaped": l_shaped(out, quick, engine),
            "coupling": modal_coupling(out, quick, engine),
            "modes": modes_vs_parameters(out, quick, engine),
        }
        res["hoisting"] = residual_while_hoisting(
            out, quick, lambda label, task, points: sweep(engine, label, task, points)
        )
    shapes = mode_shapes(out)
    schedule_figure(out / "hoisting_schedule.png")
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
    for k, (m, s) in res["l_shaped"].items():
        lines.append(f"- {k}: {1e3 * m:.1f} +/- {1e3 * s:.1f} mm")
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
        "- trolley: follow (length-scheduled ZV) over a ZV fixed at 1.5 m, worst final "
        "length: "
        + (
            "-"
            if res["hoisting"]["trolley_follow_over_fixed_max"] is None
            else f"{res['hoisting']['trolley_follow_over_fixed_max']:.2f}"
        ),
        "- how the impulses are timed: hoisting_schedule.png",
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
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return res
