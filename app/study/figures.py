"""Study figures: box plots per condition and per-distance means (PNG, and as images)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def study_figure(trials: list[dict]) -> plt.Figure:
    """A figure: completion time and button pushes by condition, and time vs distance."""
    done = [t for t in trials if t["status"] == "done" and not t["practice"]]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    conds = ("unshaped", "shaped")
    for ax, key, label in ((axes[0], "completion_time_s", "completion time (s)"),
                           (axes[1], "button_pushes", "button pushes")):  # fmt: skip
        data = [[t[key] for t in done if t["setting"] == c] for c in conds]
        if any(data):
            ax.boxplot([d or [np.nan] for d in data], tick_labels=conds)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    ax = axes[2]
    for c, color in zip(conds, ("tab:red", "tab:blue")):
        ds = sorted({t["distance_m"] for t in done if t["setting"] == c})
        means = [np.mean([t["completion_time_s"] for t in done
                          if t["setting"] == c and t["distance_m"] == d]) for d in ds]  # fmt: skip
        ax.plot(ds, means, "o-", color=color, label=c)
    ax.set(xlabel="bridge move distance (m)", ylabel="mean completion time (s)")
    ax.legend()
    ax.grid(alpha=0.3)
    return fig


def study_png(path: str | Path, trials: list[dict]) -> Path:
    fig = study_figure(trials)
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def study_image(trials: list[dict]) -> np.ndarray:
    """The same figure as an RGB array (for the viser panel)."""
    fig = study_figure(trials)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img
