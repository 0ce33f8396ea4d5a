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

from app.figures import plt, save
from app.figures.report import shaper_factors, time_responses  # noqa: E402
from app.report.common import sweep, write_csv  # noqa: E402
from app.report.drawings import Drawings
from app.report.hoisting import residual_while_hoisting, schedule_figure  # noqa: E402
from app.report.modes import modes_vs_parameters  # noqa: E402
from app.report.moves import l_shaped, residual_vs_distance  # noqa: E402
from app.report.sections import Section, write_html, write_markdown, write_pdf
from app.report.sweeptime import sweep_time  # noqa: E402
from app.report.tasks import coupling_rows  # noqa: E402
from app.report.thesis import thesis_table  # noqa: E402
from app.sweep.engine import Engine  # noqa: E402
from plant import axis_modes, modes, nominal  # noqa: E402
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
    released = [(label, l1, l2, k, f, r["t"], r["phi"])
                for (label, l1, l2, _, k, f), r in zip(cases, done)]  # fmt: skip
    drawings.draw("modal_coupling", draw_modal_coupling, released, name="modal_coupling.png")
    return {"max_coupling": max(r[6] for r in rows)}


WINDOW_S = 15.0  # the coupling figure's windows: the first and the last seconds


def draw_modal_coupling(path: Path, released: list[tuple]) -> None:
    """Each bridge mode released alone, each case: the hook angles phi_1 and phi_2 in a window
    at the release and one at the end of the record (a coupled mode would change the
    pattern between them), as the thesis shows them (data in, PNG at path)."""
    # the trolley mode swings theta only: no phi to show (its window would be all zeros)
    released = [r for r in released if np.abs(r[6]).max() > 1e-6]
    cases = list(dict.fromkeys((label, l1, l2) for label, l1, l2, *_ in released))
    rows = sorted({r[3] for r in released})
    n = len(rows)
    fig, axes = plt.subplots(n, 2 * len(cases), figsize=(16, 2.2 * n), sharey="row",
                             constrained_layout=True, squeeze=False)  # fmt: skip
    for label, l1, l2, k, f, t, phi in released:
        col, row = 2 * cases.index((label, l1, l2)), rows.index(k)
        for j, (lo, hi) in enumerate(((0.0, WINDOW_S), (t[-1] - WINDOW_S, t[-1]))):
            ax = axes[row, col + j]
            sel = (t >= lo) & (t <= hi)
            ax.plot(t[sel], phi[0, sel], "C0-", lw=0.8, label="phi_1")
            ax.plot(t[sel], phi[1, sel], "C3--", lw=0.8, label="phi_2")
            ax.set_title(f"{label} ({l1:g} / {l2:g} m), mode {k + 1} ({f:.3f} Hz), "
                         f"{'first' if j == 0 else 'last'} {WINDOW_S:g} s", fontsize=8)  # fmt: skip
            ax.grid(alpha=0.3)
            if col + j == 0:
                ax.set_ylabel("hook angle (deg)")
            if row == n - 1:
                ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    save(fig, path)


def negative_result(out: Path, quick: bool) -> list[list]:
    """Thesis Figs. 2.1-2.2: at 4 deg noise and 15 dropouts, a transfer-function fit
    misidentifies bridge modes where ISSI does not; per seed, both answers and what each
    missed (no mode within 1 %). Written to negative_result.csv."""
    from app.sysid.camera import Camera
    from app.sysid.procedure import identify_frequencies
    from app.sysid.tf_fit import tf_baseline

    c = nominal()
    truth = [m.frequency_hz for m in axis_modes(c, "bridge")]

    def text(fs: list[float]) -> str:
        return ", ".join(f"{f:.3f}" for f in fs)

    def missed(fs: list[float]) -> str:
        return text([f for f in truth if not any(abs(g - f) / f < 0.01 for g in fs)])

    rows = []
    for seed in range(5 if quick else 10):
        cam = Camera(noise_peak_deg=4.0, dropouts=15, seed=seed)
        fit = [m["frequency_hz"] for m in tf_baseline(c, cam)]
        issi = [m["frequency_hz"] for m in identify_frequencies(c, "bridge", cam).modes]
        rows.append([seed, text(fit), text(issi), missed(fit), missed(issi)])
    header = ["seed", "tf_fit_hz", "issi_hz", "tf_fit_missed_hz", "issi_missed_hz"]
    write_csv(out / "negative_result.csv", header, rows)
    return rows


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
    save(fig, path)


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
        res["negative"] = negative_result(out, quick)
        drawn = drawings.finish()
    res["time_hooks"], res["sweep_time"] = drawn["time"], drawn["sweep_time"]
    res["shaper_factors"] = drawn["shaper_factors"]
    res["elapsed_s"] = time.perf_counter() - t0
    title = "dualhoist report: the thesis' analyses from the model"
    intro = [f"{'quick' if quick else 'full'} run, {res['elapsed_s']:.0f} s. Nominal crane "
             "(Table 1.2: 7 kg triangular payload 2.3 m x 1.2 m, 1.5 m cables, trolleys "
             "2.3 m apart) unless a section says otherwise; every figure also as SVG, its "
             "data as CSV."]  # fmt: skip
    sections = report_sections(res, shapes)
    write_markdown(out, title, intro, sections)
    write_html(out, title, intro, sections)
    write_pdf(out, title, sections)
    return res


def report_sections(res: dict, shapes: list[list]) -> list[Section]:
    """The report's text and figures, section by section in the thesis' order."""
    st, ls, md, ho = res["sweep_time"], res["l_shaped"], res["modes"], res["hoisting"]
    err = md["max_identification_error"]
    amp = md["max_amplitude_error"]
    follow = ho["trolley_follow_over_fixed_max"]
    return [
        Section("Swept-sine test time at ISO 7626-2's maximum rates (ch. 1)", [
            f"- over 0.3-1.5 Hz, modes at 0.3-1.5 Hz with zeta 0.01-0.1: "
            f"{st['shortest_min']:.1f} min to {st['longest_min'] / 60:.1f} h; ISSI's three "
            "40 s records: 2 min"],
            [("sweep_time", "Swept-sine test time (min, log scale, along x) over 0.3-1.5 Hz "
              "at the maximum linear and logarithmic sweep rates ISO 7626-2 recommends, for "
              "a slowest mode at the frequency up y and damping ratios 0.01-0.1; dashed: "
              "ISSI's three 40 s records (thesis Fig. 1.6).")]),
        Section("The thesis' moves in time (chs. 2 and 4)", [
            "- the moves the thesis draws, simulated on the nominal crane: a model, where "
            "Figs. 4.1 and 4.4-4.6 show the real crane"],
            [("time_responses", "Top left: 0.4 m trolley move, unshaped, both hooks' y "
              "(Fig. 4.1). Top right: 0.9 m bridge move, unshaped, hook angles phi_1, phi_2 "
              "and the payload's twist gamma in degrees (Figs. 4.4-4.6). Bottom: 0.4 m bridge "
              "move unshaped, with a ZV at the swing mode, and with SMA shapers that amplify "
              "the twist to 65 % and 100 % while suppressing swing and roll (Figs. 2.4, 2.5).")]),
        Section("Total shaper factors (ch. 3)", [],
            [("shaper_factors", "Left: total shaper factor (%) of trapezoidal moves at "
              "v = 1 m/s, a = 1 m/s² of 1.0, 1.2 and 1.4 m, and of the 1/2 BCB, 0-3 Hz "
              "(thesis Fig. 3.3). Right: the crane's own 1/2 BCB (0.33 m/s, 1 m/s²) alone and "
              "convolved with the identification's shapers, at the bridge modes.")]),
        Section("Residual amplitude vs move distance (ch. 4)", [
            f"- bridge, undamped, hook 2, unshaped: up to "
            f"{1e3 * res['residual']['bridge_unshaped_max_m']:.1f} mm p-p",
            "- shaped (convolved ZV over the bridge modes): up to "
            f"{1e3 * res['residual']['bridge_shaped_max_m']:.2f} mm p-p"],
            [("residual_vs_distance", "Residual p-p (m, log scale) of hook 1 and hook 2 after "
              "trolley and bridge moves of 0.1-2.0 m, payload 7 and 70 kg, undamped and with "
              "Table 4.1's damping, unshaped (solid) and shaped with the convolved ZV over the "
              "axis' modes (dashed) (thesis Figs. 4.7-4.9).")]),
        Section("L-shaped moves (ch. 4)", [
            *(f"- {k.replace('_', ', ')}: RA_total {1e3 * ls[k][0]:.1f} +/- "
              f"{1e3 * ls[k][1]:.1f} mm over the grid"
              for k in ("unshaped_hook1", "unshaped_hook2", "shaped_hook1", "shaped_hook2")),
            f"- shaped with {ls['shaper']}"],
            [("l_shaped", "RA_total (m) of hook 1 and hook 2 after L-shaped moves: trolley "
              "0.4-1.2 m, a 0.5 s pause, bridge 0.4-2.0 m, over the trolley distance with a "
              "line per bridge distance, unshaped and shaped (thesis Fig. 4.10).")]),
        Section("Modal coupling (ch. 4)", [
            "- largest other-mode amplitude after a single-mode release: "
            f"{100 * res['coupling']['max_coupling']:.2f} % of the released mode (a linear "
            "model's modes would not couple; the nonlinear plant's do, a little, at 3 deg)"],
            [("modal_coupling", "Each bridge mode released alone with its largest hook angle "
              "at 3 deg, equal (1.5 / 1.5 m) and unequal (1.5 / 1.0 m) cables: the hook angles "
              "phi_1 and phi_2 (deg) in the first and the last 15 s of the record (100 s with "
              "--quick, 300 s in full), as the thesis shows them per case.")]),
        Section("Modes vs parameters (ch. 4)", [
            f"- identification (ISSI) at {md['identified_points']} points; largest frequency "
            "difference from the modal analysis: " + ("-" if err is None else
                                                      f"{100 * err:.2f} %"),
            "- per-impulse amplitudes identified with SMA shapers vs the linear model (modes "
            "over 0.05 deg): largest difference " + ("-" if amp is None else
                                                      f"{100 * amp:.1f} %"),
            "",
            "| parameter | kg | value | mode | model Hz | identified Hz | error | per impulse, "
            "model (deg, hook 1 / 2) | identified |",
            "|---|---|---|---|---|---|---|---|---|",
            *md["table"]],
            [("modes_vs_parameters", "Bridge modes (swing, twist, roll) against the payload "
              "mass 5-100 kg, the payload width 0.1-4 m and the width ratio R_W 0-3.3, at 7 "
              "and 70 kg: frequency undamped and damped, and each hook's per-impulse "
              "amplitude of the linear model; x: identified by ISSI (thesis Figs. 4.11-4.13, "
              "4.15-4.18, 4.20-4.21)."),
             ("modes_amplitude_vs_frequency", "Each mode's hook displacement per impulse "
              "(m p-p) against its frequency as the parameter grows (arrows); lines: the "
              "linear model, x: ISSI's frequency and SMA-run amplitude (thesis Figs. 4.14, "
              "4.19, 4.22).")]),
        Section("Mode shapes (ch. 4)", [
            "| mode | f (Hz) | phi_1 | phi_2 | theta_1 | gamma | psi |",
            "|---|---|---|---|---|---|---|",
            *(f"| {r[0]} | {r[1]:.4f} | {r[2]:+.3f} | {r[3]:+.3f} | {r[4]:+.3f} | "
              f"{r[5]:+.3f} | {r[6]:+.3f} |" for r in shapes)],
            [("mode_shapes", "Each mode's hook angles phi_1 and phi_2 (largest hook angle = 1), "
              "nominal crane.")]),
        Section("Moves while hoisting", [
            "- trolley: the residual with follow (the length-scheduled ZV) in percent of the "
            "residual with a ZV fixed at 1.5 m, at the worst final length: "
            + ("-" if follow is None else f"{100 * follow:.0f} %")],
            [("residual_while_hoisting", "Residual p-p (mm, log scale) of a 1.0 m trolley and "
              "a 1.2 m bridge move while both cables hoist from 1.5 m to the final length: "
              "unshaped, a ZV fixed at 1.5 m, and follow (scheduled along the hoist)."),
             ("hoisting_schedule", "How scheduling times the impulses: the cable shortening "
              "1.5 -> 0.7 m and the trolley mode rising (top); each acceleration pulse's ZV "
              "impulses, fixed at 1.5 m and in the mode's phase along the hoist (bottom).")]),
        Section("The thesis' negative result: a plain transfer-function fit (ch. 2)", [
            "- at the thesis' noise (4 deg peak, 15 dropouts per record), seeds "
            f"0-{len(res['negative']) - 1}: the transfer-function fit (6 poles, output error, "
            "as MATLAB's tfest) misses a bridge mode on "
            f"{sum(bool(r[3]) for r in res['negative'])} of {len(res['negative'])} records; "
            f"ISSI on {sum(bool(r[4]) for r in res['negative'])}",
            "",
            "| seed | transfer-function fit (Hz) | ISSI (Hz) | fit misses (Hz) | ISSI misses "
            "(Hz) |",
            "|---|---|---|---|---|",
            *(f"| {r[0]} | {r[1]} | {r[2]} | {r[3] or '-'} | {r[4] or '-'} |"
              for r in res["negative"])]),
        Section("The thesis beside ours", thesis_table(res)),
    ]  # fmt: skip
