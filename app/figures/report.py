"""Report figures that are drawn, not swept: the thesis' example moves in time (Figs. 2.4,
2.5, 4.1, 4.4-4.6) and total shaper factors of the 1/2 BCB and the shapers (Fig. 3.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt
from app.report.moves import convolved_zv  # noqa: E402
from app.sysid.procedure import amplifier  # noqa: E402
from plant import axis_modes, nominal, simulate_move  # noqa: E402
from shapers import half_bcb_shaper, residual_vibration, trapezoid_shaper, zv_shaper  # noqa: E402

EXAMPLES = (("trolley", 1.0), ("bridge", 1.2))  # m: the thesis' example moves


def time_responses(path: Path) -> dict:
    """Hook positions along the move's axis after each example move, unshaped and shaped
    (convolved ZV over the axis' modes), and the drive itself."""
    c = nominal()
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True, constrained_layout=True)
    out = {}
    for col, (axis, d) in enumerate(EXAMPLES):
        seq = convolved_zv(c, axis)
        k = 0 if axis == "bridge" else 1  # x for the bridge, y for the trolleys
        drive = 0 if axis == "bridge" else 2
        settings = (("unshaped", None), ("shaped", (seq.times, seq.amplitudes)))
        for row, (label, shaper) in enumerate(settings):
            r = simulate_move(c, duration=30.0, **{axis: d, f"{axis}_shaper": shaper})
            tr = r.trajectory
            ax = axes[row, col]
            x0 = tr.drive_pos[0, drive]
            ax.plot(tr.t, tr.drive_pos[:, drive] - x0, "k-", lw=1, label=f"{axis} drive")
            ax.plot(tr.t, tr.hook_1[:, k] - tr.hook_1[0, k], "C0-", lw=0.9, label="hook 1")
            ax.plot(tr.t, tr.hook_2[:, k] - tr.hook_2[0, k], "C3-", lw=0.9, label="hook 2")
            ax.axvline(r.command_end_s, color="0.6", lw=0.8, ls=":")
            ax.set(title=f"{axis} {d:g} m, {label}", ylabel=f"{'xy'[k]} from start (m)")
            ax.grid(alpha=0.3)
            out[f"{axis}_{label}_pp_m"] = max(
                r.residual_pp_m[h]["total"] for h in ("hook1", "hook2")
            )
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)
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
    fig.savefig(path, dpi=100)
    plt.close(fig)
    with path.with_suffix(".csv").open("w") as fh:  # the left panel, as drawn
        fh.write(",".join(["f_hz", *(f"{k.replace(' ', '_')}_pct" for k in pct)]) + "\n")
        for i, x in enumerate(f):
            fh.write(",".join([f"{x:.6g}", *(repr(float(y[i])) for y in pct.values())]) + "\n")
    return {label: float(y.max()) for label, y in pct.items()}
