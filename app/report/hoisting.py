"""Report pages for moves made while hoisting (issue 12): residual sway against the
final cable length, and a picture of how length scheduling times the impulses."""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np  # noqa: E402

from app.design.follow import axis_targets, follow_design, schedule  # noqa: E402
from app.figures import plt, save
from app.report.common import write_csv
from app.report.drawings import Drawings
from app.report.tasks import move_rows  # noqa: E402
from plant import cable_length_at, nominal  # noqa: E402

START_M = 1.5
MOVES = {"bridge": 1.2, "trolley": 1.0}  # m


def residual_while_hoisting(
    out: Path, quick: bool, sweep: Callable, drawings: Drawings | None = None
) -> dict:
    """Residual p-p (m) vs final cable length, start 1.5 m: unshaped, ZV fixed at the
    start lengths, follow (length-scheduled ZV). CSV and PNG into `out`.
    sweep(label, task, points) runs the moves (the report's sweep engine); the figure
    is drawn on `drawings` (here, at once, without)."""
    c = nominal()
    finals = np.round(np.linspace(0.5, 2.5, 5 if quick else 11), 3)
    points = []
    for axis in MOVES:
        fixed = follow_design(c, axis)
        for final in finals:
            for setting, shaper in (("unshaped", None),
                                    ("fixed", [fixed.times.tolist(), fixed.amplitudes.tolist()]),
                                    ("follow", "follow")):  # fmt: skip
                points.append({"config": c.to_dict(), axis: MOVES[axis], "duration": 30.0,
                               "hoist_to": (float(final), float(final)),
                               f"{axis}_shaper": shaper,
                               "labels": {"axis": axis, "final": float(final),
                                          "setting": setting}})  # fmt: skip
    done = sweep("moves while hoisting", move_rows, points)
    # three settings per (axis, final), in that order; the worse hook of each
    worst = [max(r["hook1"], r["hook2"]) for r in done]
    rows = [[done[k]["axis"], done[k]["final"], *worst[k : k + 3]] for k in range(0, len(done), 3)]
    with (out / "residual_while_hoisting.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["axis", "final_cable_m", "unshaped_m", "fixed_zv_m", "follow_m"])
        w.writerows(rows)
    if drawings is None:
        draw_residual_while_hoisting(out / "residual_while_hoisting.png", rows)
    else:
        drawings.draw("residual_while_hoisting", draw_residual_while_hoisting, rows,
                      name="residual_while_hoisting.png")  # fmt: skip
    ratio = [r[4] / r[3] for r in rows if r[0] == "trolley" and r[1] != START_M and r[3] > 0]
    return {"rows": rows, "trolley_follow_over_fixed_max": max(ratio) if ratio else None}


def draw_residual_while_hoisting(path: Path, rows: list[list]) -> None:
    """Residual p-p per final cable length, the three settings (data in, PNG at path)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, axis in zip(axes, MOVES):
        sel = [r for r in rows if r[0] == axis]
        x = [r[1] for r in sel]
        for k, (label, style) in enumerate(
            (("unshaped", "k-"), (f"ZV fixed at {START_M} m", "C0--"), ("follow", "C3-o")), 2
        ):
            ax.semilogy(x, [1e3 * max(r[k], 1e-4) for r in sel], style, label=label)
        ax.axvline(START_M, color="0.7", lw=0.8)
        title = f"{axis} {MOVES[axis]} m while hoisting"
        ax.set(xlabel="final cable length (m), start 1.5 m", ylabel="residual p-p (mm)",
               title=title)  # fmt: skip
        ax.grid(alpha=0.3, which="both")
    axes[0].legend()
    save(fig, path)


def schedule_figure(path: Path, final: float = 0.7) -> None:
    """How scheduling works: the cable shortening, the trolley mode rising, and each
    acceleration pulse's ZV impulses, fixed at the start vs timed along the hoist."""
    c = nominal()
    hoist = (final, final)
    t = np.linspace(0.0, 9.0, 400)
    lengths = np.array([cable_length_at(c, hoist, s)[0] for s in t])
    freq = [axis_targets(c, "trolley", (v, v))[0].frequency_hz for v in lengths[::20]]
    fixed = follow_design(c, "trolley")
    sched = schedule(c, "trolley", hoist)
    lim = c.limits
    pulses = {"accel pulse": 0.0, "decel pulse": MOVES["trolley"] / lim.max_velocity}
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, constrained_layout=True)
    a1.plot(t, lengths, "k-", label="cable length (m)")
    a1.set(ylabel="cable length (m)", title=f"trolley move while hoisting 1.5 -> {final} m")
    b = a1.twinx()
    b.plot(t[::20], freq, "C3.-", label="trolley mode (Hz)")
    b.set_ylabel("trolley mode (Hz)", color="C3")
    a1.grid(alpha=0.3)
    data = [["cable length (m)", float(x), float(v)] for x, v in zip(t, lengths)]
    data += [["trolley mode (Hz)", float(x), float(v)] for x, v in zip(t[::20], freq)]
    for k, (name, s) in enumerate(pulses.items()):
        ts, amps = sched(s)
        data += [[f"{name}: ZV fixed at 1.5 m", float(s + x), float(a)]
                 for x, a in zip(fixed.times, fixed.amplitudes)]  # fmt: skip
        data += [[f"{name}: scheduled ZV", float(s + x), float(a)] for x, a in zip(ts, amps)]
        a2.vlines(s + fixed.times, k + 0.05, k + 0.05 + fixed.amplitudes, "C0", lw=3,
                  label="ZV fixed at 1.5 m" if k == 0 else None)  # fmt: skip
        a2.vlines(s + ts, k - 0.05, k - 0.05 - amps, "C3", lw=3,
                  label="scheduled ZV (in the mode's phase)" if k == 0 else None)  # fmt: skip
        a2.text(s, k + 0.65, name, fontsize=8)
    a2.set(xlabel="time (s)", ylabel="impulses (per pulse)", yticks=[])
    a2.legend(loc="upper right", fontsize=8)
    save(fig, path)
    write_csv(path.with_suffix(".csv"), ["series", "t_s", "value"], data)
