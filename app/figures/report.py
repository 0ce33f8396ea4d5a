"""Report figures that are drawn, not swept: the thesis' moves in time (Figs. 2.4, 2.5,
4.1, 4.4-4.6) and the total shaper factors of Fig. 3.3."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt, save
from app.report.moves import convolved_zv  # noqa: E402
from app.sysid.procedure import amplifier  # noqa: E402
from plant import CraneConfig, axis_modes, nominal, simulate_move  # noqa: E402
from shapers import (  # noqa: E402
    TargetMode,
    half_bcb_shaper,
    residual_vibration,
    sma_shaper,
    trapezoid_shaper,
    zv_shaper,
)

SMA_CASES = (("SMA 65 %", 0.65), ("SMA 100 %", 1.0))  # Figs. 2.4, 2.5: V_a at the twist


def thesis_moves(c: CraneConfig) -> dict[str, tuple[str, dict]]:
    """The moves the thesis draws in time, by case: (figure, simulate_move's arguments)."""
    ms = axis_modes(c, "bridge")
    zv = zv_shaper(ms[0].frequency_hz, ms[0].damping_ratio)  # at the swing mode
    cases = {
        "trolley 0.4 m, unshaped": ("Fig. 4.1", {"trolley": 0.4}),
        "bridge 0.9 m, unshaped": ("Figs. 4.4-4.6", {"bridge": 0.9}),
        "bridge 0.4 m, unshaped": ("Figs. 2.4, 2.5", {"bridge": 0.4}),
        "bridge 0.4 m, ZV (swing)": ("Figs. 2.4, 2.5", {"bridge": 0.4, "bridge_shaper": zv}),
    }
    for label, va in SMA_CASES:  # amplify the twist, suppress swing and roll (Table 2.1)
        sma = sma_shaper([TargetMode(ms[0].frequency_hz), TargetMode(ms[2].frequency_hz)],
                         TargetMode(ms[1].frequency_hz, bound=va))  # fmt: skip
        cases[f"bridge 0.4 m, {label}"] = ("Figs. 2.4, 2.5", {"bridge": 0.4, "bridge_shaper": sma})
    return {k: (fig, {a: ((v.times, v.amplitudes) if hasattr(v, "times") else v)
                      for a, v in kw.items()}) for k, (fig, kw) in cases.items()}  # fmt: skip


def time_responses(path: Path) -> dict:
    """The thesis' moves in time: Fig. 4.1's 0.4 m trolley move (the hooks' sway, about
    50 cm peak to peak), Figs. 4.4-4.6's 0.9 m bridge move (the hook angles phi and the
    payload's twist gamma), and Figs. 2.4-2.5's 0.4 m bridge move unshaped, with a ZV at
    the swing mode and with the SMA shapers that amplify the twist to 65 % and 100 %.
    Their residual p-p go to a CSV beside the figure; returns them by case, (hook 1,
    hook 2) in m."""
    c = nominal()
    cases = thesis_moves(c)
    runs = {k: simulate_move(c, duration=40.0, **kw) for k, (_, kw) in cases.items()}
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), constrained_layout=True)
    r = runs["trolley 0.4 m, unshaped"]
    tr = r.trajectory
    ax = axes[0, 0]
    ax.plot(tr.t, tr.drive_pos[:, 2] - tr.drive_pos[0, 2], "k-", lw=1, label="trolley drive")
    ax.plot(tr.t, tr.hook_1[:, 1] - tr.hook_1[0, 1], "C0-", lw=0.9, label="hook 1")
    ax.plot(tr.t, tr.hook_2[:, 1] - tr.hook_2[0, 1], "C3--", lw=0.9, label="hook 2")
    ax.set(title="Fig. 4.1: trolley 0.4 m, unshaped", ylabel="y from start (m)")
    r = runs["bridge 0.9 m, unshaped"]
    seen = r.trajectory.angles(c.suspension_height)
    ax = axes[0, 1]
    for key, style in (("phi_1", "C0-"), ("phi_2", "C3-"), ("gamma", "C2-")):
        ax.plot(r.trajectory.t, np.degrees(seen[key]), style, lw=0.9, label=key)
    ax.set(title="Figs. 4.4-4.6: bridge 0.9 m, unshaped: hook angles and twist",
           ylabel="angle (deg)")  # fmt: skip
    for col, hook in enumerate(("hook_1", "hook_2")):
        ax = axes[1, col]
        for k, (label, run) in enumerate((k, v) for k, v in runs.items() if "0.4 m, " in k
                                         and k.startswith("bridge")):  # fmt: skip
            h = getattr(run.trajectory, hook)
            ax.plot(run.trajectory.t, h[:, 0] - h[0, 0], lw=0.9, color=f"C{k}",
                    label=label.split(", ")[1])  # fmt: skip
        ax.set(title=f"Figs. 2.4, 2.5: bridge 0.4 m, {hook.replace('_', ' ')}",
               ylabel="x from start (m)")  # fmt: skip
    for ax in axes.flat:
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, path)
    out = {k: tuple(r.residual_pp_m[h]["total"] for h in ("hook1", "hook2"))
           for k, r in runs.items()}  # fmt: skip
    with path.with_suffix(".csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["figure", "case", "hook1_residual_pp_m", "hook2_residual_pp_m"])
        for k, r in runs.items():
            w.writerow([cases[k][0], k, repr(r.residual_pp_m["hook1"]["total"]),
                        repr(r.residual_pp_m["hook2"]["total"])])  # fmt: skip
    return out


FIG_3_3_DISTANCES = (1.0, 1.2, 1.4)  # m, at v = 1 m/s and a = 1 m/s^2 (Miller 2015 Fig. 3.3)


def shaper_factors(path: Path) -> dict:
    """Fig. 3.3 as the thesis draws it: the total shaper factors of trapezoidal moves
    (v = 1 m/s, a = 1 m/s^2) of 1.0, 1.2 and 1.4 m, peaking at 400 %, and of the 1/2 BCB
    at 200 %, 0-3 Hz; beside it, the 1/2 BCB convolved with the identification's shapers
    (a ZV at the swing mode, the convolved ZV over the bridge modes, the SMA that
    amplifies the twist) at the crane's modes. The left panel's curves go to a CSV beside
    the figure; returns each curve's peak (%)."""
    c = nominal()
    ms = axis_modes(c, "bridge")
    found = [{"frequency_hz": m.frequency_hz} for m in ms]
    f = np.linspace(0.0, 3.0, 3001)
    thesis = {f"trapezoid {d:g} m": trapezoid_shaper(d, 1.0, 1.0) for d in FIG_3_3_DISTANCES}
    thesis["1/2 BCB"] = half_bcb_shaper(1.0)  # accelerate 1 s at 1 m/s^2, then coast
    pct = {label: 100 * residual_vibration(seq, f) for label, seq in thesis.items()}
    base = half_bcb_shaper(c.limits.max_velocity / c.limits.max_accel)  # the crane's own
    shaped = {
        "1/2 BCB": base,
        "1/2 BCB * ZV (swing)": base.convolve(zv_shaper(ms[0].frequency_hz, ms[0].damping_ratio)),
        "1/2 BCB * convolved ZV (3 modes)": base.convolve(convolved_zv(c, "bridge")),
        "1/2 BCB * SMA (twist amplified)": base.convolve(amplifier(found, 1)),
    }
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 4.5), constrained_layout=True)
    for label, y in pct.items():
        left.plot(f, y, lw=1.2, ls="--" if label == "1/2 BCB" else "-", label=label)
    left.set(xlabel="frequency (Hz)", ylabel="total shaper factor (%)", ylim=(0, 420),
             title="Fig. 3.3: trapezoids at v = 1 m/s, a = 1 m/s², and the 1/2 BCB")  # fmt: skip
    g = np.linspace(0.02, 1.5, 1500)
    top = 0.0
    for label, seq in shaped.items():
        y = 100 * residual_vibration(seq, g)
        top = max(top, float(y.max()))
        right.plot(g, y, lw=1.2, label=label)
    for name, m in zip(("swing", "twist", "roll"), ms):
        right.axvline(m.frequency_hz, color="0.5", lw=0.8, ls="--")
        right.text(m.frequency_hz, 0.02 * top, f" {name}", fontsize=8, rotation=90, va="bottom")
    right.set(xlabel="frequency (Hz)", ylabel="total shaper factor (%)", ylim=(0, 1.08 * top),
              title=f"the crane's 1/2 BCB ({base.times[-1]:.2f} s) and the identification's"
              " shapers")  # fmt: skip
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, path)
    with path.with_suffix(".csv").open("w") as fh:  # the left panel, as drawn
        fh.write(",".join(["f_hz", *(f"{k.replace(' ', '_')}_pct" for k in pct)]) + "\n")
        for i, x in enumerate(f):
            fh.write(",".join([f"{x:.6g}", *(repr(float(y[i])) for y in pct.values())]) + "\n")
    return {label: float(y.max()) for label, y in pct.items()}
