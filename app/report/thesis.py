"""The thesis beside ours: every number the thesis text gives that the model can compute,
with the report's own value, the difference and a verdict at a stated tolerance. Numbers
from the thesis' experiments (a real crane, real operators) are listed too, marked as
such: a model cannot match a measurement by construction, and the row says so.

Thesis numbers: A. Miller (2015), as SPEC.md quotes them (chapter and figure in `source`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from plant import axis_modes, modes, nominal
from plant.mode_names import name_modes
from plant.presets import preset
from shapers import TargetMode, residual_vibration, sma_shaper, umzv_shaper


@dataclass(frozen=True)
class Row:
    quantity: str
    thesis: float
    tol: float  # the verdict's tolerance: relative (a fraction) or absolute, as `relative`
    source: str
    relative: bool = True
    experiment: bool = False  # measured on the real crane: no model value to compare


ROWS = (
    Row("trolley mode (Hz)", 0.41, 0.02, "ch. 1"),
    Row("bridge swing mode (Hz)", 0.38, 0.02, "ch. 1"),
    Row("bridge twist mode (Hz)", 0.45, 0.02, "ch. 1"),
    Row("bridge roll mode (Hz)", 0.79, 0.02, "ch. 1"),
    Row("trolley 0.4 m move, residual p-p, hook 1 (m)", 0.50, 0.05, "Fig. 4.1"),
    Row("trolley 0.4 m move, residual p-p, hook 2 (m)", 0.50, 0.05, "Fig. 4.1"),
    Row("bridge 0.9 m move, residual p-p, hook 1 (m)", 0.14, 0.10, "Figs. 4.4-4.6"),
    Row("bridge 0.9 m move, residual p-p, hook 2 (m)", 0.13, 0.10, "Figs. 4.4-4.6"),
    Row("bridge 0.4 m move with a ZV, residual p-p, hook 1 (m)", 0.02, 0.25, "Figs. 2.4, 2.5"),
    Row("bridge 0.4 m move with the SMA 65 %, residual p-p, hook 1 (m)", 0.08, 0.25,
        "Figs. 2.4, 2.5"),
    Row("bridge 0.4 m move with the SMA 100 %, residual p-p, hook 1 (m)", 0.12, 0.25,
        "Figs. 2.4, 2.5"),
    Row("SMA of Table 2.1: V at the amplified 0.45 Hz (%)", 65.0, 0.01, "Table 2.1"),
    Row("SMA of Table 2.1: V at the suppressed 0.38 and 0.79 Hz (%)", 0.0, 1e-4,
        "Table 2.1", relative=False),
    Row("UM-ZV at f: V at 3f (%)", 300.0, 0.01, "ch. 2"),
    Row("trapezoid, v = 1 m/s, a = 1 m/s^2, 1.0 m: peak shaper factor (%)", 400.0, 0.01,
        "Fig. 3.3"),
    Row("1/2 BCB: peak shaper factor (%)", 200.0, 0.01, "Fig. 3.3"),
    Row("L-shaped unshaped RA_total, hook 1, mean (m)", 0.49, 0.10, "Fig. 4.10"),
    Row("L-shaped unshaped RA_total, hook 1, SD (m)", 0.13, 0.25, "Fig. 4.10"),
    Row("L-shaped unshaped RA_total, hook 2, mean (m)", 0.55, 0.10, "Fig. 4.10"),
    Row("L-shaped unshaped RA_total, hook 2, SD (m)", 0.15, 0.25, "Fig. 4.10"),
    Row("twist per impulse at R_W = 1 (deg)", 0.0, 1e-6, "ch. 4", relative=False),
    Row("modal coupling after a single-mode release (%)", 0.0, 0.5, "ch. 4", relative=False),
    Row("study crane (calibrated preset): swing decay from 14 to 2 cm (s)", 12.0, 0.05,
        "sec. 5.3"),
    Row("study crane swing damping ratio, logarithmic decrement", 0.065, 0.0, "sec. 5.3",
        experiment=True),
    Row("study crane second bridge mode damping ratio", 0.03, 0.0, "sec. 5.3",
        experiment=True),
    Row("study crane trolley frequency, measured (Hz)", 0.43, 0.0, "sec. 5.2", experiment=True),
    Row("CBO study: completion time unshaped (s)", 35.0, 0.0, "ch. 5", experiment=True),
    Row("CBO study: completion time shaped (s)", 18.0, 0.0, "ch. 5", experiment=True),
    Row("MBO study: shaping's cut of completion time (%)", 47.0, 0.0, "ch. 5", experiment=True),
)  # fmt: skip


def closed_forms() -> dict[str, float]:
    """The rows the report computes here, not in a sweep: shapers' V and the decay."""
    # Table 2.1 at the thesis' rounded frequencies: amplify 0.45, suppress 0.38 and 0.79
    sma = sma_shaper([TargetMode(0.38), TargetMode(0.79)], TargetMode(0.45, bound=0.65))
    # the study crane as calibrated to the thesis' measurements: its swing mode's own
    # frequency and damping from the modal analysis, not the thesis' numbers again
    swing = name_modes(modes(preset("study-measured")))["swing"]
    w = 2 * math.pi * swing.frequency_hz
    return {
        "SMA of Table 2.1: V at the amplified 0.45 Hz (%)": 100 * float(
            residual_vibration(sma, 0.45)),
        "SMA of Table 2.1: V at the suppressed 0.38 and 0.79 Hz (%)": 100 * float(
            max(residual_vibration(sma, [0.38, 0.79]))),
        "UM-ZV at f: V at 3f (%)": 100 * float(residual_vibration(umzv_shaper(0.4), 1.2)),
        # t = ln(A0 / A) / (zeta w), the envelope of a damped swing
        "study crane (calibrated preset): swing decay from 14 to 2 cm (s)": (
            math.log(14 / 2) / (swing.damping_ratio * w)),
    }  # fmt: skip


def ours(res: dict) -> dict[str, float]:
    """The report's own value of every model row."""
    c = nominal()
    bridge = [m.frequency_hz for m in axis_modes(c, "bridge")]
    ls, pp, sf = res["l_shaped"], res["time_hooks"], res["shaper_factors"]
    return {
        "trolley mode (Hz)": axis_modes(c, "trolley")[0].frequency_hz,
        "bridge swing mode (Hz)": bridge[0],
        "bridge twist mode (Hz)": bridge[1],
        "bridge roll mode (Hz)": bridge[2],
        "trolley 0.4 m move, residual p-p, hook 1 (m)": pp["trolley 0.4 m, unshaped"][0],
        "trolley 0.4 m move, residual p-p, hook 2 (m)": pp["trolley 0.4 m, unshaped"][1],
        "bridge 0.9 m move, residual p-p, hook 1 (m)": pp["bridge 0.9 m, unshaped"][0],
        "bridge 0.9 m move, residual p-p, hook 2 (m)": pp["bridge 0.9 m, unshaped"][1],
        "bridge 0.4 m move with a ZV, residual p-p, hook 1 (m)": pp["bridge 0.4 m, ZV (swing)"][0],
        "bridge 0.4 m move with the SMA 65 %, residual p-p, hook 1 (m)":
            pp["bridge 0.4 m, SMA 65 %"][0],
        "bridge 0.4 m move with the SMA 100 %, residual p-p, hook 1 (m)":
            pp["bridge 0.4 m, SMA 100 %"][0],
        "trapezoid, v = 1 m/s, a = 1 m/s^2, 1.0 m: peak shaper factor (%)": sf["trapezoid 1 m"],
        "1/2 BCB: peak shaper factor (%)": sf["1/2 BCB"],
        "L-shaped unshaped RA_total, hook 1, mean (m)": ls["unshaped_hook1"][0],
        "L-shaped unshaped RA_total, hook 1, SD (m)": ls["unshaped_hook1"][1],
        "L-shaped unshaped RA_total, hook 2, mean (m)": ls["unshaped_hook2"][0],
        "L-shaped unshaped RA_total, hook 2, SD (m)": ls["unshaped_hook2"][1],
        "twist per impulse at R_W = 1 (deg)": res["modes"]["twist_at_rectangle_deg"],
        "modal coupling after a single-mode release (%)": 100 * res["coupling"]["max_coupling"],
        **closed_forms(),
    }  # fmt: skip


def verdict(row: Row, value: float) -> tuple[str, str]:
    """(difference, verdict) of our value against the thesis' at the row's tolerance."""
    if row.relative and row.thesis:
        d = (value - row.thesis) / row.thesis
        ok = abs(d) <= row.tol
        return f"{100 * d:+.1f} %", f"{'ok' if ok else 'differs'} (within {100 * row.tol:g} %)"
    d = value - row.thesis
    return f"{d:+.2g}", f"{'ok' if abs(d) <= row.tol else 'differs'} (within {row.tol:g})"


def thesis_table(res: dict) -> list[str]:
    """Markdown rows: each thesis number, ours, the difference and the verdict."""
    mine = ours(res)
    lines = ["| quantity | source | thesis | ours | difference | verdict |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for r in ROWS:
        if r.experiment:
            lines.append(f"| {r.quantity} | {r.source} | {r.thesis:g} | - | - | "
                         "experiment: a model cannot match it |")  # fmt: skip
            continue
        v = mine[r.quantity]
        diff, word = verdict(r, v)
        lines.append(f"| {r.quantity} | {r.source} | {r.thesis:g} | {v:.4g} | {diff} | {word} |")
    return lines
