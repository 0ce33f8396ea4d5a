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
from app.sysid.procedure import identify_amplitudes, identify_frequencies  # noqa: E402
from plant import (  # noqa: E402
    axis_modes,
    modes,
    nominal,
    run_batch,
    run_segments,
    simulate_move,
    step_amplitudes,
)
from plant.modal import displaced_state, modal_basis, modal_coordinates  # noqa: E402
from shapers import convolve_all, zv_shaper  # noqa: E402


class Progress:
    def __init__(self, label: str, total: int) -> None:
        self.label, self.total, self.done, self.t0 = label, max(total, 1), 0, time.perf_counter()

    def step(self, *_: object) -> None:
        self.done += 1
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


def _shaper(c, axis: str):
    ms = axis_modes(c, axis)
    seq = convolve_all([zv_shaper(m.frequency_hz, m.damping_ratio) for m in ms])
    return seq.times, seq.amplitudes


def residual_vs_distance(out: Path, quick: bool) -> dict:
    ds = np.round(np.linspace(0.1, 2.0, 8 if quick else 20), 3)
    dur = 30.0 if quick else 60.0
    tasks = []
    for damping in (False, True):
        c = nominal().replace(damping=damping)
        for axis in ("trolley", "bridge"):
            sh = _shaper(c, axis)
            for shaped in (False, True):
                for d in ds:
                    tasks.append((c, damping, axis, shaped, sh if shaped else None, float(d)))
    bar = Progress("residual vs distance", len(tasks))

    def one(t):
        c, damping, axis, shaped, sh, d = t
        kw = {axis: d, f"{axis}_shaper": sh}
        r = simulate_move(c, duration=dur, **kw).residual_pp_m
        bar.step()
        return [
            axis,
            "damped" if damping else "undamped",
            "shaped" if shaped else "unshaped",
            d,
            r["hook1"]["total"],
            r["hook2"]["total"],
        ]

    rows = run_batch(one, tasks)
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


def l_shaped(out: Path, quick: bool) -> dict:
    trolley = np.round(np.linspace(0.4, 1.2, 3 if quick else 5), 3)
    bridge = np.round(np.linspace(0.4, 2.0, 4 if quick else 9), 3)
    c = nominal()
    sh_t, sh_b = _shaper(c, "trolley"), _shaper(c, "bridge")
    tasks = [(float(a), float(b), s) for a in trolley for b in bridge for s in (False, True)]
    bar = Progress("L-shaped moves", len(tasks))

    def one(t):
        a, b, s = t
        r = simulate_move(
            c,
            trolley=a,
            bridge=b,
            pause=0.5,
            trolley_shaper=sh_t if s else None,
            bridge_shaper=sh_b if s else None,
            duration=30.0 if quick else 60.0,
        )
        bar.step()
        return [
            a,
            b,
            "shaped" if s else "unshaped",
            r.residual_pp_m["hook1"]["total"],
            r.residual_pp_m["hook2"]["total"],
        ]

    rows = run_batch(one, tasks)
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


def modal_coupling(out: Path, quick: bool) -> dict:
    T = 100.0 if quick else 300.0
    rows = []
    bar = Progress("modal coupling", 8)
    example = None
    for label, changes in (
        ("equal cables", {}),
        ("unequal cables", {"cable_length_1": 1.2, "cable_length_2": 1.6}),
    ):
        c = nominal().replace(**changes)
        freqs, _ = modal_basis(c)
        for k in range(4):
            w = np.zeros(4)
            w[k] = 0.03
            tr = run_segments(
                c, np.array([0.0, T]), np.zeros((1, 6)), state=displaced_state(c, w), record_every=5
            )
            eta = modal_coordinates(c, tr.com, tr.quat)
            amp = np.abs(eta).max(axis=0)
            rows.append([label, k + 1, float(freqs[k]), float(np.delete(amp, k).max() / amp[k])])
            if example is None and k == 0:
                example = (tr.t, eta)
            bar.step()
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


def modes_vs_parameters(out: Path, quick: bool) -> dict:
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
    record = 40.0 if quick else 60.0
    bar = Progress("modes vs parameters", len(cfgs))

    def one(item):
        name, mass, v, c = item
        ms = axis_modes(c, "bridge")
        all_hz = [m.frequency_hz for m in modes(c)]
        per_step = np.degrees(step_amplitudes(c, "bridge"))  # model, rows in all_hz order
        damped = axis_modes(c.replace(damping=True), "bridge")
        vals = [x for (n2, m2, x, _) in cfgs if n2 == name and m2 == mass]
        picks = [vals[-1]] if n_id == 1 else [vals[0], vals[len(vals) // 2], vals[-1]]
        found = []
        if v in picks:
            # the thesis' characterization: frequencies, then SMA runs for amplitudes
            ident = identify_frequencies(c, "bridge", record_s=record)
            amps = identify_amplitudes(c, ident, record_s=record) if ident.modes else []
            found = [(m["frequency_hz"], a["per_impulse_deg"]) for m, a in zip(ident.modes, amps)]
        bar.step()
        rows = []
        for i, m in enumerate(ms):
            f = m.frequency_hz
            k = int(np.argmin([abs(x - f) for x in all_hz]))
            d = min(damped, key=lambda e: abs(e.frequency_hz - f))
            idf, ida = None, [None, None]
            near = [x for x in found if abs(x[0] - f) < 0.05 * f]
            if near:
                idf, ida = min(near, key=lambda x: abs(x[0] - f))
            rows.append(
                [name, mass, v, i + 1, f, idf, per_step[k, 0], per_step[k, 1], *ida,
                 d.frequency_hz, d.damping_ratio]
            )  # fmt: skip
        return rows

    rows = [r for rs in run_batch(one, cfgs) for r in rs]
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


def build_report(out_dir: str | Path, quick: bool = False) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res = {
        "residual": residual_vs_distance(out, quick),
        "l_shaped": l_shaped(out, quick),
        "coupling": modal_coupling(out, quick),
        "modes": modes_vs_parameters(out, quick),
    }
    shapes = mode_shapes(out)
    bar = Progress("moves while hoisting", 2 * (5 if quick else 11))
    res["hoisting"] = residual_while_hoisting(out, quick, bar.step)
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
