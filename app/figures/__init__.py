"""Every figure the app draws (report pages, studies, sweeps, the Design tab's maps),
and matplotlib set up once: the Agg backend, for a server without a display. Modules
that draw take `plt` from here, never from matplotlib directly."""

import matplotlib

matplotlib.use("Agg")

from matplotlib import pyplot as plt  # noqa: E402

__all__ = ["plt"]
