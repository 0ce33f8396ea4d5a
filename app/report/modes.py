"""Bridge modes by name, as the thesis names them: swing, twist and roll, followed across a
parameter sweep by the continuity of their shapes rather than by frequency rank (two
modes that cross in frequency keep their names)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt, save
from app.report.common import sweep, write_csv  # noqa: E402
from app.report.drawings import Drawings
from app.report.tasks import mode_rows  # noqa: E402
from app.sweep.engine import Engine  # noqa: E402
from plant import nominal  # noqa: E402
from plant.mode_names import NAMES, name_sweep  # noqa: E402

UNITS = {
    "payload_mass": "payload mass (kg)",
    "payload_width": "payload width W (m)",
    "width_ratio": "width ratio R_W = W1 / W2",
}
SHORT = {"payload_mass": "mass", "payload_width": "width W", "width_ratio": "R_W"}
READABLE = {"payload_mass": "the payload mass", "payload_width": "the payload width W",
            "width_ratio": "the width ratio R_W"}  # fmt: skip
COLORS = {"swing": "tab:blue", "twist": "tab:orange", "roll": "tab:green"}


def _sweeps(quick: bool) -> list[tuple[str, float, np.ndarray]]:
    n = (5, 4) if quick else (12, 10)
    ratio = np.unique(np.round(np.r_[np.linspace(0.0, 3.3, n[1]), 1.0], 4))  # R_W 1: rectangle
    return [
        ("payload_mass", 7.0, np.linspace(5, 100, n[0])),
        ("payload_width", 7.0, np.linspace(0.1, 4.0, n[1])),
        ("payload_width", 70.0, np.linspace(0.1, 4.0, n[1])),
        ("width_ratio", 7.0, ratio),
        ("width_ratio", 70.0, ratio),
    ]


def _config(name: str, mass: float, v: float):
    base = nominal().replace(payload_mass=mass)
    if name == "payload_mass":
        return base.replace(payload_mass=v)
    if name == "payload_width":
        return base.replace(payload_width=v)
    # W2 = 1.2 m, W1 = R_W W2 (R_W = 0: the triangle)
    return base.replace(payload_shape="trapezoid", payload_width_1=v * 1.2) if v > 0 else base


def modes_vs_parameters(out: Path, quick: bool, engine: Engine, drawings: Drawings) -> dict:
    """Bridge modes (named) vs mass, width and width ratio: modal analysis, undamped and
    damped, the model's per-impulse hook amplitudes, and the identification procedure at
    a few points. Two views: against the parameter, and as the thesis draws it (hook
    displacement amplitude against frequency, arrows for the parameter growing)."""
    sweeps = _sweeps(quick)
    cfgs = [(name, mass, float(v), _config(name, mass, float(v)))
            for name, mass, values in sweeps for v in values]  # fmt: skip
    n_id = 1 if quick else 3  # identification at this many points per sweep (ends and middle)
    points = []
    for name, mass, v, c in cfgs:
        vals = [x for (n2, m2, x, _) in cfgs if n2 == name and m2 == mass]
        picks = [vals[-1]] if n_id == 1 else [vals[0], vals[len(vals) // 2], vals[-1]]
        points.append({"config": c.to_dict(), "identify": v in picks,
                       "record_s": 40.0 if quick else 60.0})  # fmt: skip
    done = sweep(engine, "modes vs parameters", mode_rows, points, per_chunk=1)
    named = {}
    for name, mass, _ in sweeps:  # names follow the shapes along each sweep
        idx = [i for i, (n2, m2, _, _) in enumerate(cfgs) if n2 == name and m2 == mass]
        for i, names in zip(idx, name_sweep([[m["shape"] for m in done[i]["modes"]]
                                              for i in idx])):  # fmt: skip
            named[i] = names
    rows = [
        [name, mass, v, named[i][k], m["modal_hz"], m["identified_hz"], *m["model_deg"][:2],
         *m["identified_deg"], m["damped_hz"], m["damped_zeta"], c.cable_length_1]
        for i, ((name, mass, v, c), r) in enumerate(zip(cfgs, done))
        for k, m in enumerate(r["modes"])
    ]  # fmt: skip
    write_csv(
        out / "modes_vs_parameters.csv",
        ["parameter", "mass_kg", "value", "mode", "modal_hz", "identified_hz",
         "model_hook1_per_impulse_deg", "model_hook2_per_impulse_deg",
         "identified_hook1_per_impulse_deg", "identified_hook2_per_impulse_deg",
         "damped_modal_hz", "damped_zeta"],
        [r[:12] for r in rows],
    )  # fmt: skip
    drawings.draw("modes_vs_parameters", _by_parameter, sweeps, rows,
                  name="modes_vs_parameters.png")  # fmt: skip
    drawings.draw("modes_amplitude_vs_frequency", _thesis_view, sweeps, rows,
                  name="modes_amplitude_vs_frequency.png")  # fmt: skip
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
    rect = [max(r[6], r[7]) for r in rows if r[0] == "width_ratio" and r[2] == 1.0
            and r[3] == "twist"]  # fmt: skip
    return {
        "twist_at_rectangle_deg": max(rect) if rect else float("nan"),
        "table": table,
        "identified_points": len(errs),
        "max_identification_error": max(errs) if errs else None,
        "max_amplitude_error": max(amp_errs) if amp_errs else None,
    }


def _by_parameter(path: Path, sweeps: list, rows: list) -> None:
    fig, axes = plt.subplots(3, 5, figsize=(18, 10), constrained_layout=True, sharex="col")
    for j, (name, mass, _) in enumerate(sweeps):
        sel = [r for r in rows if r[0] == name and r[1] == mass]
        for mode in NAMES:
            s = [r for r in sel if r[3] == mode]
            col, x = COLORS[mode], [r[2] for r in s]
            ax = axes[0, j]
            ax.plot(x, [r[4] for r in s], "-", color=col, label=f"{mode} undamped")
            ax.plot(x, [r[10] for r in s], ":", color=col, label=f"{mode} damped")
            ax.plot([r[2] for r in s if r[5]], [r[5] for r in s if r[5]], "kx")
            for row, h in ((1, 6), (2, 7)):
                ax = axes[row, j]
                ax.plot(x, [r[h] for r in s], "-", color=col, label=f"{mode} model")
                ax.plot([r[2] for r in s if r[h + 2]], [r[h + 2] for r in s if r[h + 2]], "kx")
        axes[0, j].set(ylabel="frequency (Hz)", title=f"varying {READABLE[name]}, {mass:g} kg")
        axes[1, j].set(ylabel="hook 1 per impulse (deg)")
        axes[2, j].set(ylabel="hook 2 per impulse (deg)", xlabel=UNITS[name])
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=6)
    axes[1, 0].legend(fontsize=6, title="x: identified", title_fontsize=6)
    save(fig, path)


def _thesis_view(path: Path, sweeps: list, rows: list) -> None:
    """Thesis Figs. 4.14, 4.19, 4.22: each mode's hook displacement amplitude per impulse
    (m p-p: 2 L sin(angle)) against its frequency, an arrow for the parameter growing."""
    fig, axes = plt.subplots(2, 5, figsize=(18, 7), constrained_layout=True)
    data = []
    for j, (name, mass, _) in enumerate(sweeps):
        sel = [r for r in rows if r[0] == name and r[1] == mass]
        for hook, h in ((0, 6), (1, 7)):
            ax = axes[hook, j]
            for mode in NAMES:
                s = sorted((r for r in sel if r[3] == mode), key=lambda r: r[2])
                f = np.array([r[4] for r in s])
                amp = np.array([2 * r[12] * np.sin(np.radians(r[h])) for r in s])
                data += [[name, mass, r[2], mode, hook + 1, fi, a] for r, fi, a in zip(s, f, amp)]
                ax.plot(f, amp, "o-", ms=3, color=COLORS[mode], label=f"{mode}, model")
                # where ISSI ran: its frequency and its SMA runs' per-impulse amplitude
                ident = [r for r in s if r[5] and r[h + 2]]
                ax.plot([r[5] for r in ident],
                        [2 * r[12] * np.sin(np.radians(r[h + 2])) for r in ident], "kx",
                        label="identified (ISSI)" if mode == NAMES[0] else None)  # fmt: skip
                if len(f) >= 2:
                    ax.annotate("", xy=(f[-1], amp[-1]), xytext=(f[-2], amp[-2]),
                                arrowprops={"arrowstyle": "->", "color": COLORS[mode]})  # fmt: skip
            ax.set(xlabel="frequency (Hz)", ylabel=f"hook {hook + 1} amplitude per impulse (m p-p)",
                   title=f"{SHORT[name]} growing, {mass:g} kg")  # fmt: skip
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    save(fig, path)
    header = ["parameter", "mass_kg", "value", "mode", "hook", "frequency_hz",
              "amplitude_per_impulse_m_pp"]  # fmt: skip
    write_csv(path.with_suffix(".csv"), header, data)
