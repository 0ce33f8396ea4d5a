"""A sweep's residual over its swept fields: a line (one field), a heat map (two), a
scatter of the first two (more, or random points)."""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt


def residual(row: dict) -> float:
    """The larger hook's total peak-to-peak residual, m (nan for a faulted row)."""
    r = row.get("residual_pp_m")
    return float(max(r["hook1"]["total"], r["hook2"]["total"])) if r else float("nan")


def sweep_png(path: str | Path, rows: list[dict], fields: list[str]) -> Path:
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    z = np.array([residual(r) for r in rows]) * 1e3
    xs = [np.array([r[f] for r in rows], dtype=float) for f in fields[:2]]
    grid = len(fields) == 2 and len(set(xs[0])) * len(set(xs[1])) == len(rows)
    if len(fields) == 1:
        order = np.argsort(xs[0])
        ax.plot(xs[0][order], z[order], "o-")
        ax.set(xlabel=fields[0], ylabel="residual p-p (mm)")
    elif grid:
        ux, uy = np.unique(xs[0]), np.unique(xs[1])
        img = np.full((uy.size, ux.size), np.nan)
        for x, y, v in zip(xs[0], xs[1], z):
            img[np.searchsorted(uy, y), np.searchsorted(ux, x)] = v
        m = ax.pcolormesh(ux, uy, img, shading="nearest", cmap="viridis")
        fig.colorbar(m, ax=ax, label="residual p-p (mm)")
        ax.set(xlabel=fields[0], ylabel=fields[1])
    else:
        m = ax.scatter(xs[0], xs[1], c=z, cmap="viridis", s=12)
        fig.colorbar(m, ax=ax, label="residual p-p (mm)")
        ax.set(xlabel=fields[0], ylabel=fields[1])
    ax.grid(alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
