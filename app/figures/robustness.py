"""The 2-D robustness maps as one image: the design and the axis' active shaper."""

from __future__ import annotations

import numpy as np  # noqa: E402

from app.figures import plt

UNITS = {"payload_mass": "payload mass (kg)", "cable_length": "cable length (m)"}


def map_image(maps: dict[str, dict], active_label: str) -> np.ndarray:
    """RGB image: worst V (%) over two parameters, one heat map per shaper, one scale."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True, sharey=True)
    top = max(100 * np.nanmax(m["worst_v"]) for m in maps.values())
    for ax, (name, m) in zip(axes, maps.items()):
        img = ax.pcolormesh(m["values_1"], m["values_2"], 100 * np.asarray(m["worst_v"]),
                            shading="nearest", cmap="magma_r", vmin=0, vmax=top)  # fmt: skip
        ax.contour(m["values_1"], m["values_2"], 100 * np.asarray(m["worst_v"]), [5.0],
                   colors="#0077cc", linewidths=1.5)  # fmt: skip
        ax.set(title="this design" if name == "design" else active_label,
               xlabel=UNITS[m["parameters"][0]])  # fmt: skip
    axes[0].set_ylabel(UNITS[maps["design"]["parameters"][1]])
    fig.colorbar(img, ax=axes, label="worst V over the modes (%), blue line: 5 %")
    fig.canvas.draw()
    out = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return out
