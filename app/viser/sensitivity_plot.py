"""The Design tab's sensitivity plot: its uPlot series, scales and axes, and the data
rows for one design (or none). Kept apart from the panel so the rows can be checked
without a server.

Series after f: the design, the shaper it is compared with, the total shaper of a BCB
move, one spike per plant mode of the selected axis (named: swing 0.384 Hz), V_tol,
the SI ranges and the 5 % insensitivity band (shaded over the whole height), and the
unshaped run's spectrum on a second axis (percent of its peak). Spikes and bands are
fill only: a stroke would draw a line along the floor across the plot. On a log V axis
every curve is floored at FLOOR_PCT (a log axis has no 0).
"""

from __future__ import annotations

import numpy as np

from app.sysid.estimators import hooks_spectrum_pct

CLEAR = "rgba(0,0,0,0)"
MAX_SPIKES = 4
FLOOR_PCT = 0.01  # a log V axis' floor: 1e-4 of the unshaped response
# Legend rows: a spike's or a band's "value" under the cursor is a drawing height, not a
# reading, so its value cell is hidden; unused rows are hidden whole; the recommended
# candidate of the comparison plot reads bold. One rule set for the page (see STYLE).
NO_VALUE, UNUSED, BEST = "dh-novalue", "dh-unused", "dh-best"
STYLE = (
    f"<style>.uplot .{NO_VALUE} .u-value {{display: none}}"
    f" .uplot tr.{UNUSED} {{display: none}}"
    f" .uplot .{BEST} .u-label {{font-weight: 700}}</style>"
)
MODE_COLORS = ("#d62728", "#e377c2", "#bcbd22", "#17becf")
SERIES_HEAD = (
    {"label": "design %", "stroke": "#1f77b4", "width": 2},
    {"label": "compare %", "stroke": "#999999", "dash": [6, 4]},
    {"label": "total %", "stroke": "#2ca02c"},
)
SERIES_TAIL = (
    {"label": "V_tol %", "stroke": "#9467bd", "dash": [3, 3], "width": 1},
    {"label": "SI bands", "stroke": CLEAR, "fill": "rgba(148,103,189,0.22)", "width": 0,
     "class": NO_VALUE},
    {"label": "5 % band", "stroke": CLEAR, "fill": "rgba(31,119,180,0.14)", "width": 0,
     "class": NO_VALUE},
    {"label": "unshaped run % of peak", "stroke": "#8c564b", "width": 1, "scale": "spec"},
)  # fmt: skip
N_SERIES = len(SERIES_HEAD) + MAX_SPIKES + len(SERIES_TAIL)
SPECTRUM_LABEL = SERIES_TAIL[-1]["label"]
X_AXIS = {"label": "frequency (Hz)"}
Y_AXIS = {"label": "residual vibration V (%)"}
SPEC_AXIS = {"scale": "spec", "side": 1, "label": "unshaped run (% of peak)",
             "grid": {"show": False}}  # fmt: skip
# room above the top tick label, which the title row otherwise clips
PADDING = (12, 8, 0, 0)


def series(
    mode_names: list[str], has_spectrum: bool, has_total: bool = True, has_bands: bool = True
) -> tuple[dict, ...]:
    """Every series after f: a spike per named mode ('swing 0.384 Hz'), the rest
    unused (their legend rows hidden), the spectrum's row only with a spectrum, the
    total shaper's only when it is asked for, and the SI bands' only for a design that
    has bands (a ZV or an SMA has none: an empty legend row would only say so)."""
    head = [dict(s) for s in SERIES_HEAD]
    if not has_total:
        head[2].update({"class": UNUSED, "show": False})
    spikes = []
    for k in range(MAX_SPIKES):
        name = mode_names[k] if k < len(mode_names) else f"mode {k + 1}"
        used = k < len(mode_names)
        spikes.append({"label": name, "stroke": CLEAR, "fill": MODE_COLORS[k], "width": 0,
                       "class": NO_VALUE if used else UNUSED, "show": used})  # fmt: skip
    tail = [dict(s) for s in SERIES_TAIL]
    if not has_bands:
        tail[1].update({"class": UNUSED, "show": False})
    if not has_spectrum:
        tail[-1].update({"class": UNUSED, "show": False})
    return (*head, *spikes, *tail)


def axes(has_spectrum: bool) -> tuple[dict, ...]:
    """No right-hand axis without a spectrum to read on it."""
    return (X_AXIS, Y_AXIS, SPEC_AXIS) if has_spectrum else (X_AXIS, Y_AXIS)


def scales(log_f: bool, log_v: bool = False, f_span: tuple[float, float] | None = None) -> dict:
    """A numeric (never date) frequency axis, base-10 log if asked, spanning the data
    (uPlot would round a log axis out to whole decades); V linear or log from FLOOR_PCT;
    the spectrum's axis fixed at 0-110 %."""
    x: dict = {"time": False}
    if log_f:
        x.update(distr=3, log=10)
        if f_span is not None:
            x.update(auto=False, range=[float(f_span[0]), float(f_span[1])])
    y: dict = {"distr": 3, "log": 10} if log_v else {}
    return {"x": x, "y": y, "spec": {"auto": False, "range": [0, 110]}}


def spectrum_pct(records: list[dict]) -> tuple[np.ndarray, np.ndarray] | None:
    """The unshaped run's spectrum in percent of its peak: the first of an
    identification's runs without a shaper, where a shaped run's spectrum would show
    the modes its shaper left rather than the crane's."""
    rec = next((r for r in records if r.get("shaper") is None or r["shaper"].n == 1), None)
    return None if rec is None else hooks_spectrum_pct(rec["t"], rec["y1"], rec["y2"])


def rows(
    f: np.ndarray,
    v_pct: np.ndarray,
    compare_pct: np.ndarray,
    total_pct: np.ndarray,
    plant_hz: list[float],
    vtol_pct: float,
    ranges: list[tuple[float, float]],
    band_5pct: tuple[float, float] | None,
    spectrum: tuple[np.ndarray, np.ndarray] | None,
    log_f: bool,
    log_v: bool = False,
) -> tuple[np.ndarray, ...]:
    """The plot's data tuple (f first). A log axis cannot show f = 0: it starts at the
    first positive frequency; a log V axis shows nothing under FLOOR_PCT."""
    keep = f > 0 if log_f else np.ones(f.shape, bool)
    f, v_pct, compare_pct, total_pct = f[keep], v_pct[keep], compare_pct[keep], total_pct[keep]
    floor = FLOOR_PCT if log_v else 0.0
    top = max(100.0, float(np.max(v_pct)), float(np.max(compare_pct)), float(np.max(total_pct)))
    spikes = []
    for fm in plant_hz[:MAX_SPIKES]:
        s = np.full_like(f, floor)
        if f[0] <= fm <= f[-1]:  # reaching the curves' own top
            s[int(np.argmin(np.abs(f - fm)))] = top
        spikes.append(s)
    spikes += [np.full_like(f, floor)] * (MAX_SPIKES - len(spikes))
    si = np.full_like(f, floor)
    for lo, hi in ranges:
        si[(f >= lo) & (f <= hi)] = top
    five = np.full_like(f, floor)
    if band_5pct is not None:
        five[(f >= band_5pct[0]) & (f <= band_5pct[1])] = top
    spec = np.zeros_like(f)
    if spectrum is not None:
        spec = np.interp(f, spectrum[0], spectrum[1], left=0.0, right=0.0)
    curves = [np.maximum(c, floor) for c in (v_pct, compare_pct, total_pct)]
    return f, *curves, *spikes, np.full_like(f, vtol_pct), si, five, spec


def blank(f: np.ndarray, log_v: bool = False) -> tuple[np.ndarray, ...]:
    """No design: every curve at its floor (an infeasible design leaves none standing)."""
    return (f, *[np.full_like(f, FLOOR_PCT if log_v else 0.0)] * N_SERIES)
