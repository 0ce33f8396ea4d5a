"""Every figure the app draws (report pages, studies, sweeps, the Design tab's maps),
and matplotlib set up once: the Agg backend, for a server without a display. Modules
that draw take `plt` from here, never from matplotlib directly."""

import matplotlib

matplotlib.use("Agg")

from pathlib import Path  # noqa: E402

from matplotlib import pyplot as plt  # noqa: E402

__all__ = ["plt", "save"]


def save(fig, path: Path, dpi: int = 100) -> None:
    """fig as PNG at path and as SVG beside it (vector, for a paper), then closed."""
    fig.savefig(path, dpi=dpi)
    fig.savefig(Path(path).with_suffix(".svg"))
    plt.close(fig)
