"""The Design tab's Robustness plot: V at each of the axis' modes as a parameter varies,
its series (the modes named as at the crane now, then V_tol) and its labelled axes."""

from __future__ import annotations

from app.viser.sensitivity_plot import UNUSED

MAX_MODES = 4
TITLE = "V at each mode (%) as the parameter varies"
UNITS = {"payload_mass": "payload mass (kg)", "cable_length": "cable length (m)"}
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")


def series(param: str, names: list[str]) -> tuple[dict, ...]:
    """x, V at each mode (named as at the crane now; the rows keep frequency order
    across the range; rows past the axis' modes hidden), and the V_tol line."""
    modes = [{"label": f"{names[k] if k < len(names) else f'mode {k + 1}'} V %",
              "stroke": COLORS[k], **({} if k < len(names) else
                                      {"class": UNUSED, "show": False})}
             for k in range(MAX_MODES)]  # fmt: skip
    v_tol = {"label": "V_tol %", "stroke": "#9467bd", "dash": [3, 3], "width": 1}
    return ({"label": UNITS[param]}, *modes, v_tol)


def axes(param: str) -> tuple[dict, ...]:
    return ({"label": UNITS[param]}, {"label": "residual vibration V (%)"})
