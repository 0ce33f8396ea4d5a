"""The shaper design panel (viser): edit a design and see its sensitivity curve redraw.

Every control change posts the current request to a worker thread that designs
(latest request wins: a slow SI or SMA never queues up stale work) and writes the
curve into the uPlot in place. Plant modes pre-fill the design frequencies and are
marked on the curve as spikes.
"""

from __future__ import annotations

import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import viser

from app.design.jobs import DesignBudgetError, DesignBusyError, DesignRunner
from app.design.service import (
    DESIGN_TYPES,
    DesignRequest,
    ModeSpec,
    design,
    design_modes,
    robustness,
    robustness_map,
    try_move,
)
from app.infra.storage import Store
from app.live.runtime import Runtime
from app.sysid.live import LiveRuns
from app.viser import robustness_plot as rob
from app.viser import sensitivity_plot as sens
from app.viser.drive_panel import line_plot
from app.viser.recommend_panel import RecommendSection
from app.viser.text import user_code, user_text
from app.viser.trial_gate import TrialGate
from plant import select_axis_modes
from plant.mode_names import name_modes
from shapers import SHAPER_TYPES, ImpulseSequence, residual_vibration
from shapers.export import export_spec

MAX_MODES = 4
MAP_N = 15  # grid points per parameter of the 2-D robustness map
LABELS = {name: st.label for name, st in SHAPER_TYPES.items()}
TYPE_OF = {v: k for k, v in LABELS.items()}
# every parameter of any table row, once, with its widget range (percent where it is one)
PARAMS = {p.name: p for st in SHAPER_TYPES.values() for p in st.params}
CODE_FORMATS = {"Structured Text (st)": "st", "C99 (c)": "c", "JSON table": "json",
                "CSV table": "csv"}  # fmt: skip


def vtol_pct(req: DesignRequest) -> float:
    """The request's V_tol in %, for a type that takes one; else the 5 % of the field."""
    takes_vtol = any(p.name == "vtol" for p in SHAPER_TYPES[req.type].params)
    return 100 * float((getattr(req, "vtol", None) if takes_vtol else None) or 0.05)


class DesignPanel:
    def __init__(
        self,
        server: viser.ViserServer,
        rt: Runtime,
        store: Store,
        jobs: ThreadPoolExecutor | None = None,
        designs: DesignRunner | None = None,
        sysid: LiveRuns | None = None,
    ) -> None:
        """sysid: the identification slot whose finished runs overlay their spectrum."""
        self.server, self.rt, self.store = server, rt, store
        # axis -> (f, % of peak): the unshaped run of the last identification on it, or
        # the first of the lab records read while it was selected
        self.identified: dict[str, tuple] = {}
        # the 2-D map (hundreds of modal analyses) runs in a design child: in a thread
        # here it would hold the GIL from viser and the live loop for a second or more
        self.designs = designs or DesignRunner()
        # Robustness and Try it run here, bounded, and stop with the server
        self._own_jobs = jobs is None
        self.jobs = jobs or ThreadPoolExecutor(2, thread_name_prefix="dualhoist-panel")
        gui = server.gui
        self.result: dict | None = None
        self.seq: ImpulseSequence | None = None
        self.error = ""
        self.generation = 0  # bumped per change; the worker designs the newest
        self.curve_generation = 0  # generation whose curve is on screen
        self._wake = threading.Event()
        self._drawn = threading.Condition()
        self._building = True
        self.axis = gui.add_dropdown("Axis", ("bridge", "trolley"), initial_value="bridge")
        self.type = gui.add_dropdown(
            "Shaper", tuple(LABELS[t] for t in DESIGN_TYPES), initial_value="ZV"
        )
        gui.add_html(sens.STYLE)  # the plots' legend rules (constant text, no user string)
        self._looks: tuple = ((), False, True, True)  # (mode names, spectrum?, total?, bands?)
        self._scales_drawn = sens.scales(False)
        self.plot = gui.add_uplot(
            data=sens.blank(np.linspace(0, 3, 3)),
            series=({"label": "f (Hz)"}, *sens.series([], False, True)),
            title="residual vibration (%) vs frequency",
            scales=self._scales_drawn,
            axes=sens.axes(False),
            padding=sens.PADDING,
            aspect=1.4,
        )
        self.log_f = gui.add_checkbox("log frequency axis", False)
        self.log_v = gui.add_checkbox("log V axis", False, hint="bands and notches read")
        self.summary = gui.add_markdown("")
        self.rows = []
        with gui.add_folder("Design modes"):
            for i in range(1, MAX_MODES + 1):
                self.rows.append(
                    {
                        "use": gui.add_checkbox(f"use mode {i}", True),
                        "f": gui.add_number(f"f{i} (Hz)", 0.4, min=0.01, max=20.0, step=0.0001),
                        "zeta": gui.add_number(f"zeta{i}", 0.0, min=0.0, max=0.9, step=0.0001),
                        "role": gui.add_dropdown(
                            f"SMA role {i}", ("suppress", "amplify"), initial_value="suppress"
                        ),
                    }
                )
        with gui.add_folder("Parameters"):
            self.params = {name: self._param_widget(p) for name, p in PARAMS.items()}
            self.fmax = gui.add_number("plot to (Hz)", 3.0, min=0.5, max=20.0, step=0.5)
            self.total = gui.add_checkbox("total shaper of a BCB move", False)
            self.total_d = gui.add_number("move distance (m)", 1.2, min=0.05, max=10.0, step=0.05)
            self.compare = gui.add_dropdown(
                "compare with", ("active shaper", "none"), initial_value="active shaper"
            )
        with gui.add_folder("Apply / save"):
            self.apply_axis = gui.add_dropdown(
                "apply to", ("bridge", "trolley", "hoist"), initial_value="bridge"
            )
            self.apply = gui.add_button("Apply to live axis", color="green")
            self.gate = TrialGate(rt, gui, "Designing, saving and exporting still work.")
            self.gate.guard(self.apply)
            self.name = gui.add_text("name", "my-design")
            self.save = gui.add_button("Save design")
            self.load_name = gui.add_dropdown(
                "saved", self._saved_names(), initial_value=self._saved_names()[0]
            )
            self.load = gui.add_button("Load")
            self.export = gui.add_button("Export JSON")
            self.code_format = gui.add_dropdown(
                "controller format", tuple(CODE_FORMATS), initial_value="Structured Text (st)",
                hint="the design digitized to the cycle (Murphy and Watanabe's split), as code",
            )  # fmt: skip
            self.code_cycle = gui.add_number("cycle (ms)", 10.0, min=0.1, max=100.0, step=0.1)
            self.export_code = gui.add_button("Export for a controller")
            self.io_text = gui.add_markdown("")
        with gui.add_folder("Robustness", expand_by_default=False):
            self.rob_param = gui.add_dropdown(
                "vary", ("payload_mass", "cable_length"), initial_value="payload_mass"
            )
            self.rob_low = gui.add_number("from", 5.0, min=0.01, step=0.1)
            self.rob_high = gui.add_number("to", 100.0, min=0.01, step=0.1)
            self.rob_param_2 = gui.add_dropdown(
                "and", ("none", "payload_mass", "cable_length"), initial_value="none",
                hint="a second parameter: a 2-D map of the worst V, beside the axis' shaper",
            )  # fmt: skip
            self.rob_low_2 = gui.add_number("from ", 1.0, min=0.01, step=0.1)
            self.rob_high_2 = gui.add_number("to ", 2.0, min=0.01, step=0.1)
            self.rob_run = gui.add_button("Compute")
            self.rob_plot = gui.add_uplot(
                data=(np.arange(2.0), *[np.zeros(2)] * (MAX_MODES + 1)),
                series=rob.series(self.rob_param.value, []), title=rob.TITLE,
                axes=rob.axes(self.rob_param.value), scales={"x": {"time": False}},
                padding=sens.PADDING, aspect=1.5,
            )  # fmt: skip
            self.rob_map = gui.add_image(np.full((8, 8, 3), 255, np.uint8), label="map",
                                         visible=False)  # fmt: skip
            self.rob_maps: dict | None = None  # {"design": map, "active": map}
        with gui.add_folder("Recommend", expand_by_default=False):
            self.recommend = RecommendSection(gui, rt, self.designs, self.jobs, self.axis)
        with gui.add_folder("Try it", expand_by_default=False):
            self.try_d = gui.add_number("move (m)", 1.2, min=0.05, max=8.0, step=0.05)
            self.try_run = gui.add_button("Simulate shaped vs unshaped")
            self.try_text = gui.add_markdown("")
            self.try_plot = line_plot(
                gui, "hook 2 position along the move", "t (s)",
                [("unshaped hook 2 (m)", "#d62728"), ("shaped hook 2 (m)", "#1f77b4")],
            )  # fmt: skip
        self.prefill()
        self._visibility()
        self._wire()
        self._building = False
        self._closed = False
        self._thread = threading.Thread(target=self._worker, name="dualhoist-design", daemon=True)
        self._thread.start()
        self._active: dict[str, tuple] = {}  # the live sequence last drawn, per axis
        self._unsubscribe = rt.subscribe(self._on_event)
        self._sysid = sysid
        if sysid is not None:
            sysid.listeners.append(self._on_identification)
            sysid.records_listeners.append(self._on_records)
        self.changed()

    def _on_identification(self, run) -> None:
        """A finished identification run: its spectrum joins the axis' curve."""
        if run.busy or run.state != "done":
            return
        spec = sens.spectrum_pct(run.records)
        if spec is not None:
            self.identified[run.s.axis] = spec
            if run.s.axis == self.axis.value:
                self.changed()

    def _on_records(self, out: dict) -> None:
        """A lab's records read: the first one's spectrum joins the selected axis' curve."""
        spec = out.get("spectrum")
        if spec:
            self.identified[self.axis.value] = (np.asarray(spec["f_hz"]), np.asarray(spec["pct"]))
            self.changed()

    def _on_event(self, ev) -> None:
        if ev.kind == "config" or (ev.kind == "modes" and ev.exact):
            # a new crane, or the same one hoisted to new lengths: its modes now fill
            # the design in (the map's interpolated modes while hoisting would redraw
            # 30 times a second; the exact ones come when the hoists stop)
            self.prefill()
            self._visibility()
            self.changed()
        elif ev.kind == "shaper" and ev.axis == self.axis.value:
            # the dashed "active shaper" curve follows a new sequence; switching shaping
            # on or off leaves it as it is (and a redraw costs the page a second)
            seq = (ev.label, ev.n_impulses, ev.duration_s)
            if self._active.get(ev.axis) != seq:
                self._active[ev.axis] = seq
                self.changed()

    def close(self) -> None:
        """Stop the worker thread (the server is going away)."""
        self._unsubscribe()
        self.gate.close()
        self.recommend.gate.close()
        if self._sysid is not None and self._on_identification in self._sysid.listeners:
            self._sysid.listeners.remove(self._on_identification)
            self._sysid.records_listeners.remove(self._on_records)
        self._closed = True
        self._wake.set()
        self._thread.join(timeout=5)
        if self._own_jobs:
            self.jobs.shutdown(wait=True, cancel_futures=True)

    # -- request <-> controls ------------------------------------------------------------
    def _param_widget(self, p):
        """A number input for a table parameter; fractions shown in %. An unset default
        (SMA's V_a: take V_a0) is 0 on the widget."""
        k = 100.0 if p.percent else 1.0
        label = f"{p.name} (%)" if p.percent else p.name
        if p.default is None:
            label += ", 0 = default"
        return self.server.gui.add_number(
            label,
            (p.default or 0.0) * k,
            min=p.low * k,
            max=p.high * k,
            step=0.1 if p.percent else 0.05,
            hint=p.about,
        )

    def _param_value(self, name: str) -> float | None:
        p = PARAMS[name]
        v = float(self.params[name].value) / (100.0 if p.percent else 1.0)
        return None if (p.default is None and v == 0.0) else v

    def prefill(self) -> None:
        """Design frequencies from the plant's modes for the chosen axis."""
        ms = design_modes(self.rt.current_config(), self.axis.value)
        for i, row in enumerate(self.rows):
            if i < len(ms):
                row["f"].value = round(ms[i].frequency_hz, 4)
                row["zeta"].value = round(ms[i].damping_ratio, 4)
                row["use"].value = True
            else:
                row["use"].value = False
            row["role"].value = "amplify" if (len(ms) > 1 and i == 1) else "suppress"

    def _visibility(self) -> None:
        """Show each type's own parameters only."""
        t = TYPE_OF[self.type.value]
        n_axis = len(design_modes(self.rt.current_config(), self.axis.value))
        for i, row in enumerate(self.rows):
            shown = i < max(n_axis, 1) or bool(row["use"].value)
            row["use"].visible = row["f"].visible = row["zeta"].visible = shown
            row["role"].visible = shown and SHAPER_TYPES[t].roles
        takes = {p.name for p in SHAPER_TYPES[t].params}
        for name, h in self.params.items():
            h.visible = name in takes

    def request(self) -> DesignRequest:
        modes = [
            ModeSpec(
                frequency_hz=float(r["f"].value),
                damping_ratio=float(r["zeta"].value),
                include=bool(r["use"].value),
                role=r["role"].value,
            )
            for r in self.rows
            if r["use"].value
        ]
        move = {"distance": float(self.total_d.value)} if self.total.value else None
        lim = self.rt.config.limits
        if move:
            move.update(accel=lim.max_accel, v_max=lim.max_velocity)
        return DesignRequest(
            type=TYPE_OF[self.type.value],
            modes=modes or [ModeSpec(frequency_hz=float(self.rows[0]["f"].value), include=False)],
            **{name: self._param_value(name) for name in self.params},
            f_max=float(self.fmax.value),
            points=601,
            move=move,
        )

    def changed(self, *_: object) -> None:
        if self._building:
            return
        self.generation += 1
        self._wake.set()

    def _wire(self) -> None:
        self.type.on_update(lambda _: self._visibility())
        for h in [
            self.type,
            *self.params.values(),
            self.fmax,
            self.log_f,
            self.log_v,
            self.total,
            self.total_d,
            self.compare,
        ]:
            h.on_update(self.changed)
        for row in self.rows:
            for h in row.values():
                h.on_update(self.changed)

        @self.axis.on_update
        def _(_: viser.GuiEvent) -> None:
            self._building = True
            self.prefill()
            self._visibility()
            self.apply_axis.value = self.axis.value
            self._building = False
            self.changed()

        self.apply.on_click(lambda _: self._apply())
        self.save.on_click(lambda _: self._save())
        self.load.on_click(lambda _: self._load())
        self.export.on_click(self._export)
        self.export_code.on_click(lambda ev: self.jobs.submit(self._export_code, ev.client))
        self.rob_run.on_click(lambda _: self.jobs.submit(self._robustness))
        self.try_run.on_click(lambda _: self.jobs.submit(self._try))

    def state(self) -> dict:
        """What the panel shows now (for REST and tests)."""
        return {
            "generation": self.generation,
            "drawn_generation": self.curve_generation,
            "request": self.request().model_dump(),
            "result": self.result,
            "error": self.error,
        }

    # -- the worker ----------------------------------------------------------------------
    def _worker(self) -> None:
        while True:
            self._wake.wait()
            self._wake.clear()
            if self._closed:
                return
            gen = self.generation
            try:
                req = self.request()
                self.summary.content = (
                    "_designing..._" if SHAPER_TYPES[req.type].params else self.summary.content
                )
                # a searched design (SI, SMA) in a design child: off the GIL the live
                # loop and viser need, with the BLAS threads REST's designs have, so the
                # impulses equal what PUTting its spec installs, bit for bit
                searched = SHAPER_TYPES[req.type].searched
                # the crane's modes as its owner keeps them (what the spikes show and
                # REST's designs use), not a modal analysis of our own per redraw
                plant = [(m.frequency_hz, m.damping_ratio)
                         for m in select_axis_modes(self.rt.modes, self.axis.value)]  # fmt: skip
                if searched:  # its curves too, in the child
                    res, out = self.designs.run_dict(req, plant, wait=True)
                else:
                    res = design(req)
                    out = res.to_dict(plant)
                if gen != self.generation:
                    continue  # a newer change is waiting; skip drawing stale work
                self.result = out
                self.seq = res.shaper
                self.error = ""
                self._draw(req)
            except Exception as exc:  # the panel says why; the loop never dies
                if gen == self.generation:
                    self.error = str(exc)
                    self.result, self.seq = None, None
                    self._blank()
                    self.summary.content = f"**Cannot design this:** {user_text(exc)}"
            with self._drawn:
                self.curve_generation = gen
                self._drawn.notify_all()

    def wait_drawn(self, timeout: float = 30.0) -> None:
        """Block until the newest change is designed and drawn (TimeoutError if not)."""
        gen = self.generation
        with self._drawn:
            if not self._drawn.wait_for(lambda: self.curve_generation >= gen, timeout):
                raise TimeoutError(f"the design panel did not draw within {timeout:g} s")

    def _draw(self, req: DesignRequest) -> None:
        r = self.result
        f = np.asarray(r["curve"]["f_hz"])
        v = 100 * np.asarray(r["curve"]["v"])
        cmp = np.zeros_like(f)
        if self.compare.value == "active shaper":  # its curve alone, on the design's grid
            active = self.rt.shaper(self.axis.value)
            cmp = 100 * residual_vibration(
                ImpulseSequence(active["times"], active["amplitudes"]), f, 0.0
            )
        tot = 100 * np.asarray(r["total_curve"]["v"]) if "total_curve" in r else np.zeros_like(f)
        vtol = vtol_pct(req)
        ins = r.get("insensitivity_5pct") or {}
        five = (ins["f_low"], ins["f_high"]) if ins.get("f_low") is not None else None
        log_f, log_v = bool(self.log_f.value), bool(self.log_v.value)
        named = self._axis_modes()
        spectrum = self.identified.get(self.axis.value)
        looks = (tuple(n for n, _ in named), spectrum is not None, "total_curve" in r,
                 "ranges" in r)  # fmt: skip
        if looks != self._looks:  # rows and axes change with the axis, a new crane or a type
            self._looks = looks
            self.plot.series = ({"label": "f (Hz)"}, *sens.series(list(looks[0]), *looks[1:]))
            self.plot.axes = sens.axes(looks[1])
        positive = f[f > 0]
        scales = sens.scales(log_f, log_v, (positive[0], positive[-1]) if positive.size else None)
        if scales != self._scales_drawn:  # a new scale redraws the whole chart: only if new
            self._scales_drawn = scales
            self.plot.scales = scales
        self.plot.data = sens.rows(
            f, v, cmp, tot, [hz for _, hz in named], vtol,
            [(lo, hi) for lo, hi, _ in r.get("ranges", [])], five, spectrum, log_f, log_v,
        )  # fmt: skip
        self.summary.content = self._summary_text()

    def _blank(self) -> None:
        """No design: no curve of one left standing beside the reason."""
        self.plot.data = sens.blank(np.asarray(self.plot.data[0]), bool(self.log_v.value))

    def _axis_modes(self) -> list[tuple[str, float]]:
        """The selected axis' plant modes now, named as the thesis names them
        ('swing 0.384 Hz'), in frequency order."""
        axis = self.axis.value if self.axis.value in ("bridge", "trolley") else "bridge"
        now = self.rt.modes  # one snapshot: they follow the hoists
        ms = select_axis_modes(now, axis)
        try:
            names = {id(m): n for n, m in name_modes(now).items()}
        except ValueError:  # a crane whose modes the names do not fit: numbered
            names = {}
        return [(f"{names.get(id(m), f'mode {k + 1}')} {m.frequency_hz:.3f} Hz", m.frequency_hz)
                for k, m in enumerate(ms)]  # fmt: skip

    def _summary_text(self) -> str:
        r = self.result
        lines = [
            f"**{LABELS[r['type']]}**: {r['n_impulses']} impulses, {r['duration_s']:.3f} s "
            f"({r['duration_periods']:.2f} periods of the lowest mode)"
        ]
        if r.get("spec"):  # the design by name: what a PUT of it installs, and what it was for
            lines.append(f"spec: `{r['spec']}`")
        ins = r.get("insensitivity_5pct")
        if ins and ins["f_low"] is not None:
            lines.append(
                f"5 % insensitivity: {ins['f_low']:.3f}-{ins['f_high']:.3f} Hz"
                f" ({100 * ins['relative_width']:.1f} %)"
            )
        lines.append(
            "V at plant modes: "
            + ", ".join(
                f"{m['frequency_hz']:.3f} Hz: {100 * m['v']:.2f} %"
                for m in r.get("v_at_plant_modes", [])
            )
        )
        if "total_shaper_factor" in r:
            lines.append(
                "total shaper factor: "
                + ", ".join(f"{100 * m['v']:.1f} %" for m in r["total_shaper_factor"])
            )
        rows = "\n".join(
            f"| {t:.4f} | {a:+.4f} |" for t, a in list(zip(r["times"], r["amplitudes"]))[:30]
        )
        more = f"\n\n({r['n_impulses'] - 30} more impulses)" if r["n_impulses"] > 30 else ""
        return "\n\n".join(lines) + f"\n\n| t (s) | A |\n|---|---|\n{rows}{more}"

    # -- actions ---------------------------------------------------------------------------
    def _apply(self) -> None:
        if self.seq is None:
            self.io_text.content = "Nothing to apply: " + user_text(self.error or "no design yet")
            return
        try:
            self.rt.set_shaper(
                self.apply_axis.value, self.seq, self.result.get("spec") or "panel design", True
            )
            self.io_text.content = f"Applied to the {self.apply_axis.value} axis."
        except Exception as exc:
            self.io_text.content = f"**Not applied:** {user_text(exc)}"

    def _saved_names(self) -> tuple[str, ...]:
        names = tuple(d["name"] for d in self.store.designs())
        return names or ("(none saved)",)

    def _save(self) -> None:
        if self.seq is None:
            self.io_text.content = "Nothing to save: " + user_text(self.error or "no design yet")
            return
        name = self.name.value.strip()
        try:
            self.store.save_design(
                name,
                self.request().model_dump(),
                list(self.seq.times),
                list(self.seq.amplitudes),
                self.result.get("spec"),
            )
        except ValueError as exc:
            self.io_text.content = f"**Not saved:** {user_text(exc)}"
            return
        self.load_name.options = self._saved_names()
        self.load_name.value = name
        self.io_text.content = f"Saved as {user_code(name)}."

    def _load(self) -> None:
        d = self.store.design(self.load_name.value)
        if d is None:
            self.io_text.content = "No such saved design."
            return
        req = DesignRequest(**d["params"])
        self._building = True
        self.type.value = LABELS[req.type]
        for i, row in enumerate(self.rows):
            if i < len(req.modes):
                m = req.modes[i]
                row["f"].value, row["zeta"].value = m.frequency_hz, m.damping_ratio
                row["use"].value, row["role"].value = m.include, m.role
            else:
                row["use"].value = False
        for name, h in self.params.items():
            v = getattr(req, name)
            h.value = (0.0 if v is None else v) * (100 if PARAMS[name].percent else 1)
        self._building = False
        self.changed()
        self.io_text.content = f"Loaded {user_code(d['name'])}."

    def _export(self, event: viser.GuiEvent) -> None:
        if self.result is None or event.client is None:
            return
        body = {k: self.result[k] for k in ("type", "times", "amplitudes", "duration_s", "spec")}
        body["request"] = self.request().model_dump()
        event.client.send_file_download(
            f"{self.name.value or 'design'}.json", json.dumps(body, indent=2).encode()
        )

    def _export_code(self, client: viser.ClientHandle | None) -> None:
        """The design digitized to the cycle and written as code, downloaded (C: the
        header and the source). Digitizing redesigns the spec: in a design child."""
        spec = (self.result or {}).get("spec")
        if client is None or spec is None:
            self.io_text.content = "Nothing to export: " + user_text(self.error or "no design")
            return
        fmt = CODE_FORMATS[self.code_format.value]
        try:
            out = self.designs.call(export_spec, spec, float(self.code_cycle.value) / 1e3, fmt,
                                    self.name.value or "design", wait=True)  # fmt: skip
        except (ValueError, DesignBudgetError, DesignBusyError) as exc:
            self.io_text.content = f"**Not exported:** {user_text(exc)}"
            return
        for name, text in out["files"].items():
            client.send_file_download(name, text.encode(), save_immediately=True)
        left = ", ".join(f"{m['frequency_hz']:.4g} Hz {100 * m['residual']:.3g} %"
                         for m in out["modes"])  # fmt: skip
        self.io_text.content = (
            f"Exported {', '.join(user_code(n) for n in out['files'])} at "
            f"{self.code_cycle.value:g} ms; residual left: {left or 'no named modes'}."
        )

    def _robustness(self) -> None:
        if self.seq is None:
            return
        lo, hi = float(self.rob_low.value), float(self.rob_high.value)
        if self.rob_param_2.value != "none":
            self._robustness_map(lo, hi)
            return
        self.rob_map.visible = False
        try:
            r = robustness(
                self.seq,
                self.rt.config,
                self.axis.value,
                self.rob_param.value,
                list(np.linspace(lo, hi, 15)),
            )
        except ValueError as exc:
            self.io_text.content = f"**Robustness:** {user_text(exc)}"
            return
        x = np.array([row["value"] for row in r["rows"]])
        ys = [
            100
            * np.array(
                [row["modes"][k]["v"] if k < len(row["modes"]) else 0.0 for row in r["rows"]]
            )
            for k in range(MAX_MODES)
        ]
        param = self.rob_param.value
        names = [n.rsplit(" ", 2)[0] for n, _ in self._axis_modes()]  # as at the crane now
        self.rob_plot.series = rob.series(param, names)
        self.rob_plot.axes = rob.axes(param)
        vtol = vtol_pct(self.request())
        self.rob_plot.data = (x, *ys, np.full_like(x, vtol))

    def _robustness_map(self, lo: float, hi: float) -> None:
        """The worst V over the axis' modes on a grid of two parameters, for the design and
        for the axis' active shaper, side by side as heat maps (the sweep engine)."""
        from app.figures.robustness import map_image

        axis = self.axis.value
        first = (self.rob_param.value, list(np.linspace(lo, hi, MAP_N)))
        lo2, hi2 = float(self.rob_low_2.value), float(self.rob_high_2.value)
        second = (self.rob_param_2.value, list(np.linspace(lo2, hi2, MAP_N)))
        try:
            if hi <= lo or hi2 <= lo2:
                raise ValueError("each range needs from < to")
            maps = {
                name: self.designs.call(robustness_map, seq, self.rt.config, axis, first, second,
                                        wait=True)
                for name, seq in (("design", self.seq),
                                  ("active", self.rt.shaper_sequence(axis)))
            }  # fmt: skip
        except (ValueError, DesignBudgetError, DesignBusyError) as exc:
            self.io_text.content = f"**Robustness:** {user_text(exc)}"
            self.rob_map.visible, self.rob_maps = False, None  # no stale map beside the error
            return
        self.rob_maps = maps
        self.rob_map.image = map_image(maps, f"{axis} shaper: {self.rt.shaper(axis)['label']}")
        self.rob_map.visible = True

    def _try(self) -> None:
        if self.seq is None:
            return
        self.try_text.content = "_simulating..._"
        t0 = time.perf_counter()
        d = float(self.try_d.value)
        try:
            r = try_move(self.rt.config, self.axis.value, self.seq, d)
        except ValueError as exc:
            self.try_text.content = f"**Cannot simulate:** {user_text(exc)}"
            return
        res = r["residual_pp_m"]
        rows = "\n".join(
            f"| {h} | {1e3 * res['unshaped'][h]['total']:.1f} mm"
            f" | {1e3 * res['shaped'][h]['total']:.1f} mm |"
            for h in ("hook1", "hook2")
        )
        self.try_text.content = (
            f"{d:g} m {r['axis']} move, residual p-p over {r['duration_s']:g} s "
            f"({time.perf_counter() - t0:.2f} s to simulate):\n\n"
            f"| | unshaped | shaped |\n|---|---|---|\n{rows}"
        )
        h2 = r["hook2"]
        self.try_plot.data = (
            np.asarray(h2["t_s"]),
            np.asarray(h2["unshaped_m"]),
            np.asarray(h2["shaped_m"]),
        )
