"""The Identify tab (viser): run Input-Shaped System Identification on the live crane.

The crane in the 3D scene makes every move; the panel shows the record being taken,
each run's spectrum with the peaks it found, the shaper of the next run, and the
identified modes next to the modal analysis. One run at a time; an operator's press
on the pendant aborts it.
"""

from __future__ import annotations

import numpy as np
import viser

from app.live.runtime import ConflictError, Runtime
from app.sysid.camera import Camera
from app.sysid.estimators import amplitude_spectrum
from app.sysid.live import LiveIdentification, LiveRuns, LiveSettings, cancelled_hz
from app.viser.sensitivity_plot import CLEAR, PADDING
from app.viser.text import short_spec, user_code, user_text
from app.viser.trial_gate import TrialGate
from plant import step_amplitudes

SPEEDS = ("1x", "2x", "4x", "8x", "16x")
NOISE = ("none", "SNR (dB)", "thesis peak (deg)")


class RecordsSection:
    """Records from a real crane: upload one CSV per run (in run order); every upload
    re-reads them all and shows the modes and the next run's shaper."""

    def __init__(self, server: viser.ViserServer, runs: LiveRuns) -> None:
        self.runs = runs
        self.files: list[tuple[str, str]] = []  # (name, text), in upload order
        gui = server.gui
        with gui.add_folder("Records from a real crane", expand_by_default=False):
            gui.add_markdown(
                "One CSV per run: a header row, `t` in s (uniform steps), angles in "
                "degrees, exact zeros as dropouts. Run the *next shaper* on the crane, "
                "record, upload, repeat until nothing new."
            )
            self.columns = gui.add_text("Columns", "phi_1,phi_2", hint="angle columns")
            self.upload = gui.add_upload_button(
                "Add a record (CSV)", icon=viser.Icon.UPLOAD, mime_type=".csv,text/csv"
            )
            self.clear = gui.add_button("Clear records")
            self.text = gui.add_markdown("No records yet.")
        runs.records_listeners.append(self._show)

        @self.upload.on_upload
        def _(_: viser.GuiEvent) -> None:
            f = self.upload.value
            try:
                text = f.content.decode("utf-8-sig")
            except UnicodeDecodeError:
                self.text.content = f"**{user_text(f.name)}:** not a text file"
                return
            self.add(f.name, text)

        @self.clear.on_click
        def _(_: viser.GuiEvent) -> None:
            self.files = []
            self.runs.clear_records()
            self.text.content = "No records yet."

    def close(self) -> None:
        if self._show in self.runs.records_listeners:
            self.runs.records_listeners.remove(self._show)

    def add(self, name: str, text: str) -> None:
        """Add one record and analyse them all (the answer comes by the listener)."""
        from app.design.jobs import DesignBusyError
        from app.sysid.records import parse_columns

        self.files.append((name, text))
        self.text.content = f"Reading {len(self.files)} records..."
        try:
            self.runs.identify_records(
                [t for _, t in self.files], [n for n, _ in self.files],
                parse_columns(self.columns.value),
            )  # fmt: skip
        except (ValueError, DesignBusyError) as exc:
            self.files.pop()  # a bad file is not kept: fix it and upload again
            self.text.content = f"**Not added:** {user_text(exc)}"

    def _show(self, out: dict) -> None:
        self.text.content = records_markdown(out)


def records_markdown(out: dict) -> str:
    """The answer for a lab: modes, runs, and the shaper of the next run."""
    cols = out["columns"]
    rows = [f"**{len(out['modes'])} modes** in {len(out['records'])} records "
            f"({', '.join(user_text(r['name']) for r in out['records'])})", "",
            f"| f (Hz) | +/- sd | zeta | amplitude {' / '.join(cols)} (deg) |",
            "|---|---|---|---|"]  # fmt: skip
    for m in out["modes"]:
        sd = m["frequency_sd_hz"]
        amps = " / ".join(f"{a:.3f}" for a in m["amplitude_deg"])
        rows.append(f"| {m['frequency_hz']:.4f} | {'-' if sd is None else f'{sd:.1e}'} | "
                    f"{m['damping_ratio'] or 0:.4f} | {amps} |")  # fmt: skip
    rows += ["", *runs_rows(out["iterations"]), ""]
    rows.append(
        f"**Next run's shaper** (suppresses the modes found): {user_code(out['next_shaper'])}"
    )
    if out.get("confirm_shaper"):
        rows.append(f"\nTo settle the open candidate, run: {user_code(out['confirm_shaper'])}")
    return "\n".join(rows)


def runs_rows(iterations: list[dict]) -> list[str]:
    """The runs table: what each run was, the modes it showed, what it settled."""
    rows = ["| run | shaper | modes (Hz) | result |", "|---|---|---|---|"]
    for it in iterations:
        n = None if it["shaper"] is None else len(it["shaper"]["times"])
        sh = "none" if n is None else f"{n} impulses"
        sh = {"confirm": f"SMA, {sh}", "record": "a lab's record"}.get(it["kind"], sh)
        peaks = ", ".join(f"{f:.4f}" for f in it["peaks_hz"]) or "-"
        out = [f"new {f:.4f}" for f in it["new_hz"]]
        out += [f"confirmed {c['frequency_hz']:.4f} (p {c['p']:.1g})" for c in it["confirmed"]]
        out += [f"rejected {c['candidate_hz']:.4f} (p {c['p']:.2g})" for c in it["rejected"]]
        if it["opened"]:
            o = it["opened"]
            out.append(f"candidate {o['frequency_hz']:.4f} (p {o['p']:.2g})")
        rows.append(f"| {it['iteration']} | {sh} | {peaks} | {'; '.join(out) or 'nothing new'} |")
    return rows


class IdentifyPanel:
    def __init__(self, server: viser.ViserServer, rt: Runtime, runs: LiveRuns) -> None:
        self.server, self.rt, self.runs = server, rt, runs
        runs.listeners.append(self._show)
        gui = server.gui
        self.axis = gui.add_dropdown("Axis", ("bridge", "trolley"), initial_value="bridge")
        self.estimator = gui.add_dropdown(
            "Estimator", ("parametric", "fft"), initial_value="parametric",
            hint="parametric: damped sinusoids fitted with dropouts masked; fft: peak picking",
        )  # fmt: skip
        self.distance = gui.add_number("Move (m)", 2.0, min=0.3, max=8.0, step=0.1)
        self.record = gui.add_number("Record (s)", 40.0, min=10.0, max=300.0, step=5.0)
        self.speed = gui.add_dropdown(
            "Speed", SPEEDS, initial_value="4x", hint="simulated time per wall second"
        )
        self.amplitudes = gui.add_checkbox(
            "Amplitudes", False, hint="then one SMA-shaped run per mode: per-impulse amplitudes"
        )
        with gui.add_folder("Camera", expand_by_default=False):
            self.noise = gui.add_dropdown("Noise", NOISE, initial_value="none")
            self.level = gui.add_number("Noise level", 20.0, min=0.0, max=80.0, step=0.5)
            self.dropouts = gui.add_number("Dropouts", 0, min=0, max=100, step=1)
            self.seed = gui.add_number("Seed", 0, min=0, max=10**6, step=1)
        self.start = gui.add_button("Identify", icon=viser.Icon.PLAYER_PLAY)
        self.stop = gui.add_button("Abort", color="red", disabled=True)
        self.bar = gui.add_progress_bar(0.0)
        self.status = gui.add_markdown(
            "Start with the crane at rest; the move goes toward the side with more room "
            "and the next one comes back."
        )
        self.show_run = gui.add_dropdown(
            "Show run", ("latest",), initial_value="latest", hint="which run's record to plot"
        )
        n = 2
        self.record_plot = gui.add_uplot(
            data=(np.zeros(n), np.zeros(n), np.zeros(n)),
            series=({"label": "t (s)"}, {"label": "hook 1 (deg)", "stroke": "#d62728"},
                    {"label": "hook 2 (deg)", "stroke": "#ff9896"}),
            title="hook angle record", scales={"x": {"time": False}}, aspect=1.6,
            axes=({"label": "time (s)"}, {"label": "hook angle (deg)"}), padding=PADDING,
        )  # fmt: skip
        # millidegrees: a spectrum at the thesis' noise peaks near 0.002 deg, where
        # degree ticks repeat (0.002, 0.002, 0.001); found and model marks are fill only
        self.spectrum_plot = gui.add_uplot(
            data=(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)),
            series=({"label": "f (Hz)"}, {"label": "|Y| (mdeg)", "stroke": "#1f77b4"},
                    {"label": "found", "stroke": CLEAR, "fill": "#2ca02c", "width": 0},
                    {"label": "modal analysis", "stroke": CLEAR, "fill": "#999999",
                     "width": 0}),
            title="spectrum of the last run", scales={"x": {"time": False}}, aspect=1.6,
            axes=({"label": "frequency (Hz)"}, {"label": "hook 1 amplitude (mdeg)"}),
            padding=PADDING,
        )  # fmt: skip
        self.modes_text = gui.add_markdown("")
        self.runs_text = gui.add_markdown("")
        self.apply = gui.add_button("Use identified modes as the axis shaper", disabled=True)
        self._can_apply = False  # a finished run with modes
        self.gate = TrialGate(rt, gui, "Identification waits for the trial's end.")
        self.gate.guard(self.apply, lambda: not self._can_apply)
        self.records = RecordsSection(server, runs)
        self._wire()

    def close(self) -> None:
        """The page closed: its panel no longer hears the runs."""
        if self._show in self.runs.listeners:
            self.runs.listeners.remove(self._show)
        self.records.close()
        self.gate.close()

    # -- controls -------------------------------------------------------------------
    def settings(self) -> LiveSettings:
        noise = self.noise.value
        cam = Camera(
            snr_db=float(self.level.value) if noise == NOISE[1] else None,
            noise_peak_deg=float(self.level.value) if noise == NOISE[2] else None,
            dropouts=int(self.dropouts.value),
            seed=int(self.seed.value),
        )
        return LiveSettings(
            axis=self.axis.value,
            estimator=self.estimator.value,
            distance_m=float(self.distance.value),
            record_s=float(self.record.value),
            speed=float(self.speed.value.rstrip("x")),
            amplitudes=bool(self.amplitudes.value),
            camera=cam,
        )

    def _wire(self) -> None:
        @self.start.on_click
        def _(_: viser.GuiEvent) -> None:
            self.begin()

        @self.stop.on_click
        def _(_: viser.GuiEvent) -> None:
            if self.run is not None:
                self.run.abort("aborted from the Identify panel")

        @self.apply.on_click
        def _(_: viser.GuiEvent) -> None:
            self.apply_shaper()

        @self.show_run.on_update
        def _(_: viser.GuiEvent) -> None:
            run = self.run
            if run is not None and run.records and run.state != "recording":
                self._show_record(self._picked(run))

    @property
    def run(self) -> LiveIdentification | None:
        return self.runs.current

    def begin(self) -> None:
        try:
            self.runs.start(self.settings())
        except (ValueError, ConflictError) as exc:
            self.status.content = f"**Cannot start:** {user_text(exc)}"

    def apply_shaper(self) -> None:
        """Convolved ZV at the identified frequencies (with their damping) on the axis."""
        try:
            sh = self.runs.apply_identified()
        except (ValueError, ConflictError) as exc:
            self.status.content = f"**Not applied:** {user_text(exc)}"
            return
        self.status.content = (
            f"{sh['axis']} shaper is now {user_code(short_spec(sh['label']))} (identified)"
        )

    # -- display (called from the identification thread) -------------------------------
    def _show(self, run: LiveIdentification) -> None:
        if run.busy:
            self.start.disabled, self.stop.disabled, self._can_apply = True, False, False
            self.gate.refresh()
        if run.state == "moving" and not run.records:
            self.modes_text.content = ""
        self.bar.value = 100.0 * run.progress
        head = {"done": "**Done.** ", "aborted": "**Aborted:** ", "failed": "**Failed:** "}
        self.status.content = head.get(run.state, "") + run.message
        n = min(len(run.live_t), len(run.live_y))  # the physics thread appends meanwhile
        if run.state == "recording" and n > 1:
            t = np.asarray(run.live_t[:n])
            y = np.degrees(np.asarray(run.live_y[:n]))
            self.record_plot.data = (t - t[0], y[:, 0], y[:, 1])
        options = ("latest", *[str(i + 1) for i in range(len(run.records))])
        if tuple(self.show_run.options) != options:
            self.show_run.options = options
        if run.records and run.state != "recording":
            self._show_record(self._picked(run))
        self.runs_text.content = self._runs_table(run)
        if not run.busy:
            self.start.disabled, self.stop.disabled = False, True
            self._can_apply = bool(run.ident.modes)
            self.gate.refresh()
            self.modes_text.content = self._modes_table(run)

    def _picked(self, run: LiveIdentification) -> dict:
        v = self.show_run.value
        k = len(run.records) if v == "latest" else int(v)
        return run.records[min(k, len(run.records)) - 1]

    def _show_record(self, rec: dict) -> None:
        t, y1, y2 = rec["t"], rec["y1"], rec["y2"]
        self.record_plot.data = (t - t[0], y1, y2)  # the camera's samples, dropouts and all
        f, a = amplitude_spectrum(t, y1)
        a = 1e3 * a  # deg -> mdeg
        found = np.zeros_like(f)
        top = float(a.max()) if a.size else 1.0
        for fp in rec["peaks_hz"]:
            found[int(np.argmin(np.abs(f - fp)))] = top
        model = np.zeros_like(f)
        for m in self.rt.modes:
            model[int(np.argmin(np.abs(f - m.frequency_hz)))] = 0.5 * top
        self.spectrum_plot.data = (f, a, found, model)

    def _runs_table(self, run: LiveIdentification) -> str:
        if not run.ident.iterations:
            return ""
        rows = runs_rows(run.ident.iterations)
        first_amp = len(run.ident.iterations) + 1
        for i, rec in enumerate(r for r in run.records if "amplified_hz" in r):
            rows.append(
                f"| {first_amp + i} | SMA, {rec['shaper'].n} impulses | amplifies "
                f"{rec['amplified_hz']:.4f} | (amplitude run) |"
            )
        v = self.rt.config.limits.max_velocity
        zeros = ", ".join(f"{f:.3f}" for f in cancelled_hz(run.s.distance_m, v, 1.2))
        rows.append(f"\nA {run.s.distance_m:.2f} m move leaves no residual at {zeros} Hz.")
        return "\n".join(rows)

    def _modes_table(self, run: LiveIdentification) -> str:
        if not run.ident.modes:
            return "No modes identified." if run.state == "done" else ""
        model = [m.frequency_hz for m in self.rt.modes]
        per_step = np.degrees(step_amplitudes(self.rt.config, run.s.axis))
        amps = any("per_impulse_deg" in m for m in run.ident.modes)
        # two narrow tables: the panel is too narrow for one wide one (it wrapped)
        rows = ["| f (Hz) | zeta | hook 1 / 2 (deg) | model (Hz) | error |",
                "|---|---|---|---|---|"]  # fmt: skip
        detail = ["| f (Hz) | +/- sd | shape 1 : x |" + (" per impulse (deg) |" if amps else ""),
                  "|---|---|---|" + ("---|" if amps else "")]  # fmt: skip
        for m in run.ident.modes:
            f = m["frequency_hz"]
            k = min(range(len(model)), key=lambda i: abs(model[i] - f))
            near = model[k]
            sd = m["frequency_sd_hz"]
            z = m["damping_ratio"]
            a1, a2 = m["amplitude_deg"]
            rows.append(
                f"| {f:.4f} | {'-' if z is None else f'{max(z, 0.0):.4f}'} | "
                f"{a1:.3f} / {a2:.3f} | {near:.4f} | {100 * (f - near) / near:+.2f} % |"
            )
            row = f"| {f:.4f} | {'-' if sd is None else f'{sd:.1e}'} | {m['shape'][1]:+.3f} |"
            if amps:
                p = m.get("per_impulse_deg")
                row += (
                    " - |"
                    if p is None
                    else f" {p[0]:.3f} / {p[1]:.3f} vs model {per_step[k, 0]:.3f} / "
                    f"{per_step[k, 1]:.3f} |"
                )
            detail.append(row)
        rows += ["", *detail]
        rows.append(
            "\nsd is the estimator's; a large swing runs slower than the linear model "
            "(about theta^2/16 of the frequency). Per impulse: one max-acceleration step's "
            "swing, measured with SMA runs, beside the linear model's."
        )
        return "\n".join(rows)
