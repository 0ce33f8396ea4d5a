"""The Design tab's *Recommend*: every candidate shaper over the modes' uncertainty (the
crane as it is now), the shortest that holds V_tol marked, one click to apply it."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import viser

from app.design.jobs import DesignBudgetError, DesignBusyError, DesignRunner
from app.design.recommend import recommend_payload
from app.live.runtime import Runtime
from app.viser.text import user_text
from app.viser.trial_gate import TrialGate
from plant import select_axis_modes
from shapers import ImpulseSequence


class RecommendSection:
    def __init__(self, gui: viser.GuiApi, rt: Runtime, designs: DesignRunner,
                 jobs: ThreadPoolExecutor, axis: viser.GuiDropdownHandle) -> None:  # fmt: skip
        self.rt, self.designs, self.jobs, self.axis = rt, designs, jobs, axis
        self.uncertainty = gui.add_number("uncertainty (+/- %)", 10.0, min=0.0, max=50.0,
                                          step=0.5, hint="each mode within +/- this")  # fmt: skip
        self.vtol = gui.add_number("V_tol (%)", 5.0, min=0.1, max=50.0, step=0.1)
        self.run = gui.add_button("Recommend")
        self.table = gui.add_markdown("")
        self.apply = gui.add_button("Apply recommended", color="green", disabled=True)
        self.result: dict | None = None
        self.gate = TrialGate(rt, gui, "Recommending still works.")
        self.gate.guard(self.apply, lambda: not self.result or self.result["recommended"] is None)
        self.run.on_click(lambda _: self.jobs.submit(self.recommend))
        self.apply.on_click(lambda _: self.apply_best())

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
        self.table.content = self.markdown(out, payload["step"])
        self.gate.refresh()

    @staticmethod
    def markdown(out: dict, step: float) -> str:
        best = out["recommended"]
        bands = ", ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi in out["bands_hz"])
        lines = [f"Over {bands} Hz, V_tol {100 * out['vtol']:g} %, a {step:g} m step:", ""]
        lines += ["| type | impulses | s | worst V | residual |", "|---|---|---|---|---|"]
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
        if not self.result or self.result["recommended"] is None:
            return
        best, axis = self.result["recommended"], self.result["axis"]
        seq = ImpulseSequence(best["times"], best["amplitudes"])
        try:
            self.rt.set_shaper(axis, seq, best["spec"], True)  # concrete: PUT gives it back
            self.table.content += f"\n\nApplied **{best['type']}** to the {axis} axis."
        except Exception as exc:  # moving, e-stop: say so, change nothing
            self.table.content += f"\n\n**Not applied:** {user_text(exc)}"
