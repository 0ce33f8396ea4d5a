"""Report pages for point-to-point moves: residual amplitude against move distance (thesis
Fig. 4.9, 7 and 70 kg) and L-shaped moves (Fig. 4.10, both hooks, unshaped and shaped
with the trolley ZV and a three-mode bridge SI)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.design.modes import design_targets
from app.figures import plt, save
from app.report.common import sweep, write_csv  # noqa: E402
from app.report.drawings import Drawings
from app.report.tasks import move_rows  # noqa: E402
from app.sweep.engine import Engine  # noqa: E402
from plant import CraneConfig, axis_modes, nominal  # noqa: E402
from shapers import (  # noqa: E402
    ImpulseSequence,
    convolve_all,
    shaper_type,
    zv_shaper,  # noqa: E402
)

MASSES = (7.0, 70.0)  # kg, thesis Fig. 4.9


def convolved_zv(c: CraneConfig, axis: str) -> ImpulseSequence:
    """A ZV per mode of the axis, convolved (the report's 'shaped' moves vs distance)."""
    return convolve_all([zv_shaper(m.frequency_hz, m.damping_ratio) for m in axis_modes(c, axis)])


SI_PARAMS = {"vtol": 0.02, "insensitivity": 0.05}  # V <= 2 % within +/- 5 % of each mode


def bridge_si(c: CraneConfig) -> ImpulseSequence:
    """The thesis' L-shaped bridge shaper: SI over the three bridge modes."""
    targets = design_targets(axis_modes(c, "bridge"))
    return shaper_type("si").design(targets, SI_PARAMS)


def _pair(seq: ImpulseSequence | None) -> list | None:
    return None if seq is None else [seq.times.tolist(), seq.amplitudes.tolist()]


def residual_vs_distance(out: Path, quick: bool, engine: Engine, drawings: Drawings) -> dict:
    ds = np.round(np.linspace(0.1, 2.0, 8 if quick else 20), 3)
    dur = 30.0 if quick else 60.0
    points = []
    for mass in MASSES:
        for damping in (False, True):
            c = nominal().replace(payload_mass=mass, damping=damping)
            for axis in ("trolley", "bridge"):
                sh = _pair(convolved_zv(c, axis))
                for shaped in (False, True):
                    for d in ds:
                        labels = {
                            "mass": mass,
                            "axis": axis,
                            "damping": "damped" if damping else "undamped",
                            "setting": "shaped" if shaped else "unshaped",
                            "d": float(d),
                        }
                        points.append({"config": c.to_dict(), "labels": labels, axis: float(d),
                                       f"{axis}_shaper": sh if shaped else None,
                                       "duration": dur})  # fmt: skip
    rows = [[r["mass"], r["axis"], r["damping"], r["setting"], r["d"], r["hook1"], r["hook2"]]
            for r in sweep(engine, "residual vs distance", move_rows, points)]  # fmt: skip
    write_csv(out / "residual_vs_distance.csv",
              ["payload_mass", "axis", "damping", "setting", "distance_m", "hook1_pp_m",
               "hook2_pp_m"], rows)  # fmt: skip
    drawings.draw("residual_vs_distance", draw_residual_vs_distance, rows,
                  name="residual_vs_distance.png")  # fmt: skip
    pick = lambda setting: [r for r in rows if r[:4] == [7.0, "bridge", "undamped", setting]]  # noqa: E731
    return {
        "bridge_unshaped_max_m": max(r[6] for r in pick("unshaped")),
        "bridge_shaped_max_m": max(r[6] for r in pick("shaped")),
    }


def l_shaped(out: Path, quick: bool, engine: Engine, drawings: Drawings) -> dict:
    """Thesis Fig. 4.10: trolley 0.4-1.2 m, a 0.5 s pause, bridge 0.4-2.0 m (0.1 m steps;
    0.2 m with --quick); RA_total of both hooks, unshaped and shaped (trolley ZV, bridge
    SI over the three bridge modes)."""
    step = 0.2 if quick else 0.1
    trolley = np.round(np.arange(0.4, 1.2 + 1e-9, step), 3)
    bridge = np.round(np.arange(0.4, 2.0 + 1e-9, step), 3)
    c = nominal()
    zv_t = convolved_zv(c, "trolley")
    si_b = bridge_si(c)
    t_spec = "zv:" + ",".join(f"{m.frequency_hz:.4f}" for m in axis_modes(c, "trolley"))
    name = (f"trolley {t_spec}, bridge si over the 3 modes, V_tol {SI_PARAMS['vtol']:g}, "
            f"insensitivity {SI_PARAMS['insensitivity']:g} ({si_b.n} impulses, "
            f"{si_b.duration:.2f} s)")  # fmt: skip
    points = [
        {"config": c.to_dict(), "trolley": float(a), "bridge": float(b), "pause": 0.5,
         "trolley_shaper": _pair(zv_t) if s else None, "bridge_shaper": _pair(si_b) if s else None,
         "duration": 30.0 if quick else 60.0,
         "labels": {"a": float(a), "b": float(b), "setting": "shaped" if s else "unshaped"}}
        for a in trolley for b in bridge for s in (False, True)
    ]  # fmt: skip
    rows = [[r["a"], r["b"], r["setting"], name if r["setting"] == "shaped" else "none",
             r["hook1"], r["hook2"]]
            for r in sweep(engine, "L-shaped moves", move_rows, points)]  # fmt: skip
    write_csv(out / "l_shaped.csv",
              ["trolley_m", "bridge_m", "setting", "shaper", "hook1_ra_total_m",
               "hook2_ra_total_m"], rows)  # fmt: skip
    stats = {}
    for s in ("unshaped", "shaped"):
        for h, k in (("hook1", 4), ("hook2", 5)):
            v = [r[k] for r in rows if r[2] == s]
            stats[f"{s}_{h}"] = (float(np.mean(v)), float(np.std(v, ddof=1)))
    drawings.draw("l_shaped", draw_l_shaped, rows, [float(a) for a in trolley], name,
                  name="l_shaped.png")  # fmt: skip
    return {**stats, "shaped_max_m": max(max(r[4], r[5]) for r in rows if r[2] == "shaped"),
            "shaper": name}  # fmt: skip


def draw_residual_vs_distance(path: Path, rows: list[list]) -> None:
    """Residual p-p over move distance per axis, mass and damping (data in, PNG at path)."""
    fig, axes = plt.subplots(2, 4, figsize=(18, 7), sharex=True, constrained_layout=True)
    for i, axis in enumerate(("trolley", "bridge")):
        for j, (mass, damp) in enumerate((m, d) for m in MASSES for d in ("undamped", "damped")):
            ax = axes[i, j]
            for setting, style in (("unshaped", "-"), ("shaped", "--")):
                sel = [r for r in rows if r[:4] == [mass, axis, damp, setting]]
                x = [r[4] for r in sel]
                ax.plot(x, [r[5] for r in sel], style, color="tab:blue", label=f"hook 1 {setting}")
                ax.plot(x, [r[6] for r in sel], style, color="tab:red", label=f"hook 2 {setting}")
            # log: the shaped residuals are millimetres beside the unshaped decimetres
            ax.set(title=f"{axis} moves, {mass:g} kg, {damp}", ylabel="residual p-p (m)",
                   yscale="log")  # fmt: skip
            ax.grid(alpha=0.3, which="both")
    for ax in axes[1]:
        ax.set_xlabel("move distance (m)")
    axes[0, 0].legend(fontsize=7)
    save(fig, path)


def draw_l_shaped(path: Path, rows: list[list], trolley: list[float], shaper: str) -> dict:
    """Fig. 4.10 as the thesis draws it: RA_total over the trolley distance, a line per
    bridge distance (a worker may draw it: data in, PNG at path). Returns what the axes
    hold: the x label and each line's x data, read back from matplotlib."""
    bridge = sorted({r[1] for r in rows})
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True, constrained_layout=True)
    colors = plt.cm.viridis(np.linspace(0, 1, len(bridge)))
    for i, setting in enumerate(("unshaped", "shaped")):
        for j, k in enumerate((4, 5)):
            ax = axes[i, j]
            for b, col in zip(bridge, colors):
                sel = sorted((r for r in rows if r[1] == b and r[2] == setting),
                             key=lambda r: r[0])  # fmt: skip
                ax.plot([r[0] for r in sel], [r[k] for r in sel], "o-", ms=3, color=col,
                        label=f"bridge {b:g} m")  # fmt: skip
            ax.set(title=f"hook {j + 1}, {setting}", ylabel="RA_total (m)")
            ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("trolley distance (m)")
    axes[0, 1].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Fig. 4.10: L-shaped moves, trolley then bridge (shaped: {shaper})",
                 fontsize=10)  # fmt: skip
    lines = axes[0, 0].lines
    drawn = {"xlabel": axes[1, 0].get_xlabel(),
             "lines_x": [[float(x) for x in ln.get_xdata()] for ln in lines]}  # fmt: skip
    save(fig, path)
    return drawn
