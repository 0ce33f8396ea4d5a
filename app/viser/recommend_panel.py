"""The Design tab's *Recommend*: every candidate shaper over the modes' uncertainty (the
crane as it is now), drawn together over the bands with a legend that reads like
"SI, 5 imp, 2.98 s, worst V 5.0 %, BCB residual 9.1 mm", the shortest that holds V_tol
bold; one click applies any of them."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import viser

from app.design.jobs import DesignBudgetError, DesignBusyError, DesignRunner
from app.design.recommend import CANDIDATES, recommend_payload
from app.live.runtime import Runtime
from app.viser import sensitivity_plot as sens
from app.viser.text import user_text
from app.viser.trial_gate import TrialGate
from plant import select_axis_modes
from shapers import SHAPER_TYPES, ImpulseSequence, residual_vibration

TITLE = "every candidate: V (%) over the bands"
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
POINTS = 400
Y_TOP = 4  # the V axis ends at this many V_tol
NOTHING = "(recommend first)"


def legend_text(c: dict) -> str:
    """A candidate as its legend reads: type, impulses, duration, worst V, residual."""
    label = SHAPER_TYPES[c["type"]].label
    if "error" in c:
        return f"{label}: cannot design ({user_text(c['error'], 40)})"
    text = (f"{label}, {c['n_impulses']} imp, {c['duration_s']:.2f} s, "
            f"worst V {100 * c['worst_v']:.1f} %")  # fmt: skip
    if "residual_pp_m" in c:
        text += f", BCB residual {1e3 * c['residual_pp_m']:.2g} mm"  # 9.1 mm, 0.01 mm
    return text


def compare_series(out: dict | None) -> tuple[dict, ...]:
    """x, one line per candidate (the recommended bold and wide, one that failed hidden
    from the plot and greyed), V_tol, and the bands shaded."""
    lines = []
    for k, kind in enumerate(CANDIDATES):
        c = next((c for c in (out or {}).get("candidates", []) if c["type"] == kind), None)
        s = {"label": SHAPER_TYPES[kind].label, "stroke": COLORS[k % len(COLORS)], "width": 1.5}
        if c is None or "error" in c:
            s.update(show=False, **({"label": legend_text(c)} if c else {}))
        else:
            s["label"] = legend_text(c)
            best = out["recommended"]
            if best is not None and best["type"] == kind:
                s.update(label=s["label"] + " (recommended)", width=3.5, **{"class": sens.BEST})
        lines.append(s)
    return (
        {"label": "f (Hz)"},
        *lines,
        {"label": "V_tol %", "stroke": "#9467bd", "dash": [3, 3], "width": 1},
        {"label": "bands", "stroke": sens.CLEAR, "fill": "rgba(148,103,189,0.18)", "width": 0,
         "class": sens.NO_VALUE},
    )  # fmt: skip


def v_top(out: dict) -> float:
    """The comparison's V axis ends at Y_TOP V_tol (%): above, every candidate is out."""
    return Y_TOP * 100 * out["vtol"]


def compare_rows(out: dict) -> tuple[np.ndarray, ...]:
    """Each candidate's V (%) from below the lowest band to above the highest, at each
    frequency with the damping of the nearest band's mode (as worst V is taken)."""
    bands = np.asarray(out["bands_hz"], float)
    zetas = np.asarray(out["band_zetas"], float)
    f = np.linspace(0.6 * bands[:, 0].min(), 1.4 * bands[:, 1].max(), POINTS)
    nearest = np.argmin(np.abs(f[:, None] - bands.mean(axis=1)[None, :]), axis=1)
    ys = []
    for kind in CANDIDATES:
        c = next((c for c in out["candidates"] if c["type"] == kind), None)
        if c is None or "error" in c:
            ys.append(np.zeros_like(f))
            continue
        seq = ImpulseSequence(c["times"], c["amplitudes"])
        v = np.empty_like(f)
        for j, z in enumerate(zetas):
            at = nearest == j
            v[at] = residual_vibration(seq, f[at], float(z))
        ys.append(100 * v)
    top = v_top(out)
    shade = np.zeros_like(f)
    for lo, hi in bands:
        shade[(f >= lo) & (f <= hi)] = top
    return (f, *ys, np.full_like(f, 100 * out["vtol"]), shade)


class _HiddenWhenDisabled:
    """A button group cannot be disabled in viser: hidden instead, for the trial gate."""

    def __init__(self, handle: viser.GuiButtonGroupHandle) -> None:
        self._handle = handle

    @property
    def disabled(self) -> bool:
        return not self._handle.visible

    @disabled.setter
    def disabled(self, value: bool) -> None:
        self._handle.visible = not value


class RecommendSection:
    def __init__(self, gui: viser.GuiApi, rt: Runtime, designs: DesignRunner,
                 jobs: ThreadPoolExecutor, axis: viser.GuiDropdownHandle) -> None:  # fmt: skip
        self.rt, self.designs, self.jobs, self.axis = rt, designs, jobs, axis
        self.uncertainty = gui.add_number("uncertainty (+/- %)", 10.0, min=0.0, max=50.0,
                                          step=0.5, hint="each mode within +/- this")  # fmt: skip
        self.vtol = gui.add_number("V_tol (%)", 5.0, min=0.1, max=50.0, step=0.1)
        self.run = gui.add_button("Recommend")
        self.plot = gui.add_uplot(
            data=(np.arange(2.0), *[np.zeros(2)] * (len(CANDIDATES) + 2)),
            series=compare_series(None), title=TITLE,
            axes=({"label": "frequency (Hz)"}, {"label": "residual vibration V (%)"}),
            scales={"x": {"time": False}}, padding=sens.PADDING, aspect=1.2,
        )  # fmt: skip
        self.table = gui.add_markdown("")
        self.apply = gui.add_button("Apply recommended", color="green", disabled=True)
        self.apply_any = gui.add_button_group("apply candidate", (NOTHING,), visible=False,
                                              hint="one click puts it on the axis")  # fmt: skip
        self.result: dict | None = None
        self.gate = TrialGate(rt, gui, "Recommending still works.")
        self.gate.guard(self.apply, lambda: not self.result or self.result["recommended"] is None)
        self.gate.guard(_HiddenWhenDisabled(self.apply_any), lambda: not self.result)
        self.run.on_click(lambda _: self.jobs.submit(self.recommend))
        self.apply.on_click(lambda _: self.apply_best())
        self.apply_any.on_click(lambda ev: self.apply_candidate(ev.target.value))

    def recommend(self) -> None:
        axis = self.axis.value if self.axis.value in ("bridge", "trolley") else "bridge"
        modes = select_axis_modes(self.rt.modes, axis)
        p = self.rt.pendant_state()
        payload = {"config": self.rt.current_config().to_dict(), "axis": axis,
                   "modes": [[m.frequency_hz, m.damping_ratio] for m in modes],
                   "uncertainty": float(self.uncertainty.value) / 100,
                   "vtol": float(self.vtol.value) / 100, "cable_range": None,
                   "step": p.step_x if axis == "bridge" else p.step_y}  # fmt: skip
        self.table.content = "_designing every candidate..._"
        self.result = None
        self.gate.refresh()
        try:
            out = self.designs.call(recommend_payload, payload, wait=True)
        except (ValueError, DesignBudgetError, DesignBusyError) as exc:
            self.table.content = f"**Cannot recommend:** {user_text(exc)}"
            return
        self.result = {**out, "axis": axis}
        rows = compare_rows(out)
        # the x bounds as such: the page would keep them relative to the old data's span
        self.plot.scales = {"x": {"time": False, "range": [rows[0][0], rows[0][-1]]},
                            "y": {"auto": False, "range": [0, v_top(out)]}}  # fmt: skip
        self.plot.series = compare_series(out)
        self.plot.data = rows
        self.apply_any.options = tuple(
            SHAPER_TYPES[c["type"]].label for c in out["candidates"] if "error" not in c
        ) or (NOTHING,)
        self.table.content = self.markdown(out, payload["step"])
        self.gate.refresh()

    @staticmethod
    def markdown(out: dict, step: float) -> str:
        best = out["recommended"]
        bands = ", ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi in out["bands_hz"])
        lines = [f"Over {bands} Hz, V_tol {100 * out['vtol']:g} %, a {step:g} m step:", ""]
        lines += ["| type | impulses | duration (s) | worst V | BCB residual |",
                  "|---|---|---|---|---|"]  # fmt: skip
        for r in out["candidates"]:
            if "error" in r:
                lines.append(f"| {r['type']} | - | - | cannot: {user_text(r['error'], 40)} | - |")
                continue
            marked = best is not None and r["type"] == best["type"]
            name = f"**{r['type']} (recommended)**" if marked else r["type"]
            over = "" if r["holds"] else " (over)"
            lines.append(f"| {name} | {r['n_impulses']} | {r['duration_s']:.2f} | "
                         f"{100 * r['worst_v']:.1f} %{over} | "
                         f"{1e3 * r['residual_pp_m']:.1f} mm |")  # fmt: skip
        if best is None:
            lines += ["", "None holds V_tol over the whole band: widen V_tol or narrow it."]
        return "\n".join(lines)

    def apply_best(self) -> None:
        if self.result and self.result["recommended"] is not None:
            self._apply(self.result["recommended"])

    def apply_candidate(self, label: str) -> None:
        """The candidate whose type label was clicked, onto the axis."""
        for c in (self.result or {}).get("candidates", []):
            if "error" not in c and SHAPER_TYPES[c["type"]].label == label:
                self._apply(c)
                return

    def _apply(self, c: dict) -> None:
        axis = self.result["axis"]
        seq = ImpulseSequence(c["times"], c["amplitudes"])
        label = SHAPER_TYPES[c["type"]].label
        try:
            self.rt.set_shaper(axis, seq, c["spec"], True)  # concrete: PUT gives it back
            self.table.content += f"\n\nApplied **{label}** to the {axis} axis."
        except Exception as exc:  # moving, e-stop: say so, change nothing
            self.table.content += f"\n\n**Not applied:** {user_text(exc)}"
