"""Matplotlib figures written as PNG (headless Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt
from shapers import ImpulseSequence, residual_vibration  # noqa: E402


def sensitivity_png(
    path: str | Path,
    seq: ImpulseSequence,
    title: str,
    marks_hz: list[float] | None = None,
    zeta: float = 0.0,
    f_max: float | None = None,
) -> Path:
    """Percent residual vibration vs frequency, design frequencies marked."""
    marks = list(marks_hz or [])
    top = f_max or max([3.0] + [2.5 * m for m in marks])
    f = np.linspace(0.0, top, 2000)
    v = 100 * residual_vibration(seq, f, zeta)
    fig, (ax, ax2) = plt.subplots(
        1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 1]}, constrained_layout=True
    )
    ax.plot(f, v, lw=1.6)
    for i, m in enumerate(sorted(marks)):
        ax.axvline(m, color="tab:red", ls="--", lw=1)
        # stagger labels so neighbouring modes stay readable
        ax.annotate(
            f" {m:g} Hz",
            (m, 0.96 - 0.06 * (i % 3)),
            xycoords=("data", "axes fraction"),
            color="tab:red",
            fontsize=8,
        )
    ax.axhline(5, color="gray", lw=0.8, ls=":")
    ax.set(xlabel="frequency (Hz)", ylabel="residual vibration (%)", title=title)
    ax.set_xlim(0, top)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax2.stem(seq.times, seq.amplitudes)
    ax2.set(xlabel="time (s)", ylabel="amplitude", title=f"{seq.n} impulses, {seq.duration:.3f} s")
    ax2.grid(alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def hooks_png(path: str | Path, traj, command_end_s: float) -> Path:
    """Hook x and y positions over time, the command end marked."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
    for ax, j, label in ((axes[0], 0, "x (bridge)"), (axes[1], 1, "y (trolley)")):
        ax.plot(traj.t, traj.hook_1[:, j], label="hook 1")
        ax.plot(traj.t, traj.hook_2[:, j], label="hook 2")
        ax.plot(traj.t, traj.drive_pos[:, j * 2], "k--", lw=0.8, label="trolley 1")
        ax.axvline(command_end_s, color="gray", ls=":")
        ax.set_ylabel(f"{label} (m)")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(f"hook positions (status: {traj.status})")
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
