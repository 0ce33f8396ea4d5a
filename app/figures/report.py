"""Report figures that are drawn, not swept: the thesis' example moves in time (Figs. 2.4,
2.5, 4.1, 4.4-4.6) and total shaper factors of the 1/2 BCB and the shapers (Fig. 3.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt
from app.report.moves import convolved_zv  # noqa: E402
from app.sysid.procedure import amplifier  # noqa: E402
from plant import axis_modes, nominal, simulate_move  # noqa: E402
from shapers import half_bcb_shaper, residual_vibration, zv_shaper  # noqa: E402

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


def shaper_factors(path: Path) -> None:
    """Fig. 3.3: total shaper factors V(f) of the 1/2 BCB alone and convolved with the
    shapers of the identification: a ZV at the swing mode, the convolved ZV over the
    bridge modes, and the SMA that amplifies the twist while suppressing the others."""
    c = nominal()
    ms = axis_modes(c, "bridge")
    found = [{"frequency_hz": m.frequency_hz} for m in ms]
    base = half_bcb_shaper(c.limits.max_velocity / c.limits.max_accel)  # accelerate, coast
    f = np.linspace(0.02, 1.5, 1500)
    curves = {
        "1/2 BCB": base,
        "1/2 BCB * ZV (swing)": base.convolve(zv_shaper(ms[0].frequency_hz, ms[0].damping_ratio)),
        "1/2 BCB * convolved ZV (3 modes)": base.convolve(convolved_zv(c, "bridge")),
        "1/2 BCB * SMA (twist amplified)": base.convolve(amplifier(found, 1)),
    }
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    for label, seq in curves.items():
        ax.plot(f, residual_vibration(seq, f), lw=1.2, label=label)
    for name, m in zip(("swing", "twist", "roll"), ms):
        ax.axvline(m.frequency_hz, color="0.5", lw=0.8, ls="--")
        ax.text(m.frequency_hz, ax.get_ylim()[1] * 0.95, f" {name}", fontsize=8, va="top")
    ax.set(xlabel="frequency (Hz)", ylabel="total shaper factor (per unit impulse)",
           title="total shaper factors: the 1/2 BCB and the identification's shapers")  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)
