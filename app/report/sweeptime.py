"""Thesis Fig. 1.6: how long a swept-sine test of a crane mode takes at the maximum sweep
rates ISO 7626-2 recommends, the motivation for identifying from a few shaped moves.

The rates, as D. J. Ewins quotes ISO 7626-2:1990 (Modal Testing: Theory, Practice and
Application, 2nd ed., 2000, ch. 3, on sine-sweep excitation): a linear sweep at most
54 f_r^2 eta^2 Hz/min, a logarithmic one at most 77.6 f_r eta^2 octaves/min, with
eta = 2 zeta the loss factor.
Both fall as the square of the damping: a lightly damped pendulum rings for many of its
slow periods, and a sweep must let it build up as it passes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np  # noqa: E402

from app.figures import plt, save
from app.report.common import write_csv  # noqa: E402

ISO_LINEAR = 54.0  # Hz/min per (f_r eta)^2
ISO_LOG = 77.6  # octaves/min per (f_r eta^2), f_r in Hz
BAND_HZ = (0.3, 1.5)  # the sweep covers the crane modes' range (the thesis' f_r range)
F_R = np.round(np.linspace(0.3, 1.5, 13), 3)
ZETAS = (0.01, 0.02, 0.05, 0.1)
ISSI_S = 3 * 40.0  # three 40 s records: the Identify tab's default procedure


def sweep_minutes(f_r: float, zeta: float, band: tuple[float, float] = BAND_HZ) -> tuple:
    """(linear, logarithmic) sweep time over `band` in minutes, at the rates a mode at
    f_r (Hz) with damping ratio zeta allows; the slowest mode in the band sets the rate."""
    eta = 2.0 * zeta
    linear = (band[1] - band[0]) / (ISO_LINEAR * f_r**2 * eta**2)
    log = np.log2(band[1] / band[0]) / (ISO_LOG * f_r * eta**2)
    return float(linear), float(log)


def sweep_time(out: Path) -> dict:
    """sweep_time.png and .csv over F_R x ZETAS; returns the longest and shortest times."""
    rows = [[f, z, *sweep_minutes(f, z)] for z in ZETAS for f in F_R]
    write_csv(out / "sweep_time.csv", ["f_r_hz", "zeta", "linear_min", "log_min"], rows)
    # as the thesis draws Fig. 1.6: the test time along x, the mode's frequency up y
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True, constrained_layout=True)
    for ax, k, kind in ((axes[0], 2, "linear"), (axes[1], 3, "logarithmic")):
        for z in ZETAS:
            ax.semilogx([r[k] for r in rows if r[1] == z], F_R, "o-", ms=3,
                        label=f"zeta = {z:g}")  # fmt: skip
        ax.axvline(ISSI_S / 60, color="k", ls="--", lw=1)
        ax.annotate(" ISSI: three 40 s records", (ISSI_S / 60, F_R[-1]), ha="left",
                    va="top", fontsize=8)  # fmt: skip
        ax.set(title=f"{kind} sweep over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz (ISO 7626-2 rates)",
               xlabel="sweep time (min)")  # fmt: skip
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("mode frequency f_r (Hz)")
    axes[0].legend(fontsize=8)
    save(fig, out / "sweep_time.png")
    times = [t for r in rows for t in r[2:]]
    return {"longest_min": max(times), "shortest_min": min(times)}
