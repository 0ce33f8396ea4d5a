"""The viser control panel: pendant, shaping switches, live plots and readouts.

Buttons hold-to-run through on_hold ticks (20 Hz). The button's click comes at
pointer-up: in hold mode it is the release. A gap of 0.3 s in the ticks is the dead man
(a lost pointer or connection); ticks that resume soon after it, with no click between,
are the same push (a `stutter`: app.live.pendant).
"""

from __future__ import annotations

import contextlib
import time
from collections import deque

import numpy as np
import viser

from app.live.limits import STEP_MAX_M, STEP_MIN_M
from app.live.runtime import CHANNELS, COLUMN, ConflictError, Runtime
from app.live.snapshot import Snapshot
from app.viser.camera import VIEWS
from app.viser.text import short_spec, user_code
from app.viser.trial_gate import TrialGate

HOLD_HZ = 20.0
# Space anywhere on the viser page (not while typing into a field) presses the E-STOP
# button; on a focused checkbox or button too, which it would otherwise toggle or press.
# Viser runs no script of ours, but an image's error handler in panel HTML does: it
# installs one window listener (capture phase, ahead of the focused element) per page.
SPACE_ESTOP = (
    '<img alt="" src="data:," style="display:none" onerror="if(!window.__dhSpace){'
    "window.__dhSpace=1;window.addEventListener('keydown',function(e){"
    "if(e.code!=='Space'||e.repeat)return;var t=e.target;"
    "if(t&&(t.isContentEditable||/^(TEXTAREA|SELECT)$/.test(t.tagName)||(t.tagName==='INPUT'"
    "&&!/^(checkbox|radio|button|range|color)$/i.test(t.type))))return;"
    "var b=[].slice.call(document.querySelectorAll('button')).find(function(x){"
    "return x.textContent.trim()==='E-STOP';});if(b){e.preventDefault();b.click();}},true);}"
    '">'
)
UNITS = {"both": "both", "1": 1, "2": 2}


PLOT_S = 20.0  # the live plots show this much of the record
ANGLE_MIN_DEG = 5.0  # the angle plot's least half-range
SWAY_S = 10.0  # the readout's residual sway: peak-to-peak over this much
STEP_S = 0.1  # one press of *Step* while paused
MODE_LABEL = {"step": "fixed-step", "hold": "hold-to-run"}
SPEEDS = ("0.1x", "0.25x", "0.5x", "1x", "2x", "4x", "8x", "16x")
EXPORT_S = 60.0  # Export CSV writes this much
ANGLE_COLUMNS = ("phi_1_deg", "phi_2_deg", "theta_1_deg", "theta_2_deg")
CSV_HEADER = ("t_s", "phi_1_deg", "phi_2_deg", "theta_1_deg", "theta_2_deg", "bridge_m_s",
              "trolley_1_m_s", "trolley_2_m_s", "hoist_1_up_m_s", "hoist_2_up_m_s")  # fmt: skip


# markers on the velocity plot: pendant actions and trial starts, as spikes to the top
# (fill only: a stroke would draw a line along 0)
MARKS = (("press", "#17becf"), ("release", "#7f7f7f"), ("e-stop", "#d62728"),
         ("trial start", "#e377c2"))  # fmt: skip
MARK_OF = {"press": "press", "step": "press", "release": "release", "deadman": "release",
           "estop": "e-stop"}  # fmt: skip


def event_marks(t: np.ndarray, events: list[tuple[float, str]], top: float) -> list:
    """One array per MARKS kind over the plot's times: `top` at the sample nearest each
    (sim time, kind) event inside the plotted span, 0 elsewhere."""
    out = {kind: np.zeros_like(t) for kind, _ in MARKS}
    for when, kind in events:
        if kind in out and t[0] <= when <= t[-1]:
            out[kind][int(np.argmin(np.abs(t - when)))] = top
    return [out[kind] for kind, _ in MARKS]


def live_window(rt: Runtime) -> np.ndarray:
    """The last PLOT_S of the live record as the plots show it: read once per plot tick
    and handed to every page's panel (each reading it again cost the 5 Hz tick per page)."""
    return live_rows(rt.history(PLOT_S))


def live_rows(history: np.ndarray) -> np.ndarray:
    """The runtime's live record (app.live.snapshot.HISTORY_COLUMNS) as the plots and the
    CSV show it: the hoists' velocity as "up" (their drive position is the cable length,
    so up is a negative rate)."""
    hist = np.array(history, dtype=float).reshape(-1, len(CSV_HEADER))
    for name in ("hoist_1_v", "hoist_2_v"):
        hist[:, COLUMN[name]] = -hist[:, COLUMN[name]]
    return hist


def live_csv(history: np.ndarray) -> bytes:
    rows = live_rows(history)
    lines = [",".join(CSV_HEADER)] + [",".join(f"{x:.6g}" for x in r) for r in rows]
    return ("\n".join(lines) + "\n").encode()


def y_scales(y_range: tuple[float, float] | None = None) -> dict:
    """uPlot scales: a numeric (not date) x axis, and y auto or fixed to y_range."""
    if y_range is None:
        return {"x": {"time": False}}
    return {"x": {"time": False}, "y": {"auto": False, "range": list(y_range)}}


def line_plot(
    gui, title: str, x_label: str, series: list[tuple[str, str]],
    y_range: tuple[float, float] | None = None, marks: tuple = (),
) -> viser.GuiUplotHandle:  # fmt: skip
    """A uPlot of len(series) lines against a numeric (not date) x axis, then `marks`
    (label, colour) drawn as filled spikes; data set later."""
    n = 2
    spikes = [{"label": lab, "stroke": "rgba(0,0,0,0)", "fill": col, "width": 0}
              for lab, col in marks]  # fmt: skip
    return gui.add_uplot(
        data=(np.zeros(n), *[np.zeros(n)] * (len(series) + len(marks))),
        series=(
            {"label": x_label},
            *[{"label": lab, "stroke": col} for lab, col in series],
            *spikes,
        ),
        title=title,
        scales=y_scales(y_range),
        aspect=1.5,
    )


def angle_range(peak_deg: float) -> float:
    """The angle plot's half-range: at least ANGLE_MIN_DEG (an idle crane's -0 / -0 / -0
    ticks said nothing), else the peak with a margin, in whole degrees."""
    return float(max(ANGLE_MIN_DEG, np.ceil(1.15 * peak_deg)))


class ControlPanel:
    def __init__(self, server: viser.ViserServer | viser.ClientHandle, rt: Runtime,
                 participant: bool = False) -> None:  # fmt: skip
        """server: where the panel lives (a ClientHandle: one page's own). A participant's
        panel is the pendant alone: no shaping, readout, plots or crane controls exist on
        that page, so no condition can be read from it (not even from hidden handles)."""
        self.server, self.rt = server, rt
        self.participant = participant
        gui = server.gui
        self.banner = gui.add_html("")  # e-stop, red, above everything
        self.space_key = gui.add_html(SPACE_ESTOP)
        self.gate = TrialGate(rt, gui)  # a study trial's lock, said above what it disables
        self.buttons: list = []
        with gui.add_folder("Pendant"):
            if not participant:
                self._pendant_settings(gui)
            self.bridge_buttons = gui.add_markdown("**Bridge (x)**")
            self._button("Bridge -x", "bridge", -1, None, icon=viser.Icon.ARROW_LEFT)
            self._button("Bridge +x", "bridge", +1, None, icon=viser.Icon.ARROW_RIGHT)
            self.trolley_unit = gui.add_dropdown(
                "Trolley", ("both", "1", "2"), initial_value="both"
            )
            # +y above -y, as the overhead view and the pendant page's cross read
            self._button("Trolley +y", "trolley", +1, self.trolley_unit, icon=viser.Icon.ARROW_UP)
            self._button("Trolley -y", "trolley", -1, self.trolley_unit, icon=viser.Icon.ARROW_DOWN)
            self.hoist_unit = gui.add_dropdown("Hoist", ("both", "1", "2"), initial_value="both")
            self._button("Hoist up", "hoist", +1, self.hoist_unit, icon=viser.Icon.CHEVRON_UP)
            self._button("Hoist down", "hoist", -1, self.hoist_unit, icon=viser.Icon.CHEVRON_DOWN)
            self.estop = gui.add_button("E-STOP", color="red", icon=viser.Icon.HAND_STOP,
                                        hint="or Space, anywhere on the page")  # fmt: skip
            self.estop_state = gui.add_markdown("")
            self.reset = gui.add_button("Reset e-stop", color="gray")
        self._wire_pendant()
        self.show_estop(rt.pendant_state().estop)
        if not participant:
            self._operator_folders(gui)
        self._unsubscribe = rt.subscribe(self.on_event)

    def _pendant_settings(self, gui: viser.GuiApi) -> None:
        p = self.rt.pendant_state()
        self.mode = gui.add_dropdown("Mode", ("hold-to-run", "fixed-step"),
                                     initial_value="hold-to-run")  # fmt: skip
        self.step_x = gui.add_number("Step L_x (m)", p.step_x, min=STEP_MIN_M,
                                     max=STEP_MAX_M["step_x"], step=0.05)  # fmt: skip
        self.step_y = gui.add_number("Step L_y (m)", p.step_y, min=STEP_MIN_M,
                                     max=STEP_MAX_M["step_y"], step=0.05)  # fmt: skip

    def _operator_folders(self, gui: viser.GuiApi) -> None:
        rt = self.rt
        with gui.add_folder("Shaping"):
            self.shape_boxes = {
                axis: gui.add_checkbox(f"Shape {axis}", rt.shaping[axis])
                for axis in ("bridge", "trolley", "hoist")
            }
            self.shaper_text = gui.add_markdown("")
        with gui.add_folder("Readout"):
            self.readout = gui.add_markdown("")
        with gui.add_folder("Live plots"):
            self._angle_half = ANGLE_MIN_DEG
            self.angle_plot = line_plot(
                gui, "hook angles (deg)", "t (s)",
                [("phi1", "#d62728"), ("phi2", "#ff9896"), ("theta1", "#1f77b4"),
                 ("theta2", "#aec7e8")], (-ANGLE_MIN_DEG, ANGLE_MIN_DEG),
            )  # fmt: skip
            v = 1.1 * max(d.max_velocity for d in (rt.drive(ch) for ch in CHANNELS))
            self._v_top = v
            self.vel_plot = line_plot(
                gui, "axis velocities (m/s; hoists: up positive)", "t (s)",
                [("bridge", "#e6a100"), ("trolley1", "#1f77b4"), ("trolley2", "#9467bd"),
                 ("hoist1 up", "#2ca02c"), ("hoist2 up", "#98df8a")], (-v, v),
                marks=MARKS,
            )  # fmt: skip
            # (sim time, kind) of the marks, read from the pendant log as it grows (the
            # log keeps 10 000 entries: read whole at 5 Hz it cost the GIL the physics needs)
            self._marks: deque = deque(maxlen=256)
            self._log_read = rt.pendant_log_length()
            self.export = gui.add_button("Export CSV (last 60 s)", icon=viser.Icon.DOWNLOAD)
        with gui.add_folder("Crane", expand_by_default=False):
            self.pause = gui.add_button("Pause / resume")
            self.step_once = gui.add_button("Step 0.1 s (while paused)")
            self.speed = gui.add_dropdown("Time scale", SPEEDS, initial_value="1x",
                                          hint="simulated time per wall second; the "
                                          "pendant's leases stay on the wall clock")  # fmt: skip
            for h in (self.pause, self.step_once, self.speed):  # a real crane: wall clock
                h.visible = not rt.wall_clock_only
            self.restart = gui.add_button("Reset crane")
            self.view = gui.add_dropdown("View", VIEWS, initial_value=VIEWS[0],
                                         hint="this page's camera")  # fmt: skip
            self.tensions = gui.add_checkbox(
                "Show cable tensions", False,
                hint="arrows on the hooks along the cables, 1 m per suspended weight",
            )  # fmt: skip
        self._rate: deque = deque(maxlen=64)  # (wall, sim) at each readout: the real-time factor
        for handle in (self.mode, self.step_x, self.step_y, *self.shape_boxes.values(),
                       self.speed, self.restart):  # fmt: skip
            self.gate.guard(handle)
        self._wire()
        self.refresh_text()

    # -- every change, whoever made it, arrives here ------------------------------------
    def on_event(self, ev) -> None:
        kind = ev.kind
        if kind == "estop":
            self.show_estop(ev.latched)
        if self.participant:
            return
        if kind == "shaper":
            self.shape_boxes[ev.axis].value = ev.enabled
            self.refresh_text()
        elif kind == "pendant":
            self.mode.value = MODE_LABEL[ev.mode]
            self.step_x.value, self.step_y.value = ev.step_x, ev.step_y
        elif kind in ("trial", "config"):
            if kind == "trial" and ev.state == "running":
                self._marks.append((self.rt.sim_time, "trial start"))
            self.refresh_text()

    def show_estop(self, latched: bool) -> None:
        """A latched e-stop: a red banner on top and every drive button disabled."""
        self.banner.content = (
            '<div style="background:#c62828;color:white;padding:8px;font-weight:bold;'
            'border-radius:4px">E-STOP LATCHED: drives stopped. Reset e-stop to drive.</div>'
            if latched
            else ""
        )
        for b in self.buttons:
            b.disabled = latched

    def close(self) -> None:
        self._unsubscribe()
        self.gate.close()

    def _button(self, label: str, axis: str, direction: int, unit_dd, icon) -> None:
        btn = self.server.gui.add_button(label, icon=icon)
        self.buttons.append(btn)
        rt = self.rt

        def unit() -> int | str:
            return "both" if unit_dd is None else UNITS[unit_dd.value]

        # async: viser runs these on its event loop in the order the page sent them, so
        # the button-up click never overtakes the hold's last tick (its thread pool may
        # reorder them, and a tick after the click would be a push nobody made)
        @btn.on_hold(callback_hz=HOLD_HZ)
        async def _(event: viser.GuiEvent) -> None:
            # a bad unit from a stale dropdown is ignored: never crash the callback
            with contextlib.suppress(ValueError):
                rt.tick(axis, direction, unit(), f"viser:{event.client_id}")

        @btn.on_click
        async def _(event: viser.GuiEvent) -> None:
            with contextlib.suppress(ValueError):
                rt.click(axis, direction, unit(), f"viser:{event.client_id}")

    def _wire_pendant(self) -> None:
        rt = self.rt

        @self.estop.on_click
        def _(event: viser.GuiEvent) -> None:
            rt.emergency_stop(f"viser:{event.client_id}")

        @self.reset.on_click
        def _(event: viser.GuiEvent) -> None:
            rt.reset_estop(f"viser:{event.client_id}")

    def _wire(self) -> None:
        rt = self.rt

        @self.mode.on_update
        def _(event: viser.GuiEvent) -> None:
            if event.client is None:  # our own echo of an event
                return
            try:
                rt.set_pendant_mode(
                    "step" if self.mode.value == "fixed-step" else "hold",
                    f"viser:{event.client_id}",
                )
            except ConflictError:  # a trial's lock: show the mode that stands
                self.mode.value = MODE_LABEL[rt.pendant_state().mode]

        for name, box in (("step_x", self.step_x), ("step_y", self.step_y)):

            def set_step(event: viser.GuiEvent, name: str = name, box=box) -> None:
                if event.client is None:
                    return
                try:
                    rt.set_steps(**{name: float(box.value)}, source=f"viser:{event.client_id}")
                except (ValueError, ConflictError):
                    box.value = getattr(rt.pendant_state(), name)

            box.on_update(set_step)

        for axis, box in self.shape_boxes.items():

            def toggle(event: viser.GuiEvent, axis: str = axis, box=box) -> None:
                if event.client is None:
                    return
                try:
                    rt.set_shaper(axis, None, None, bool(box.value))
                except ConflictError:
                    box.value = rt.shaping[axis]

            box.on_update(toggle)

        self.export.on_click(self.export_csv)

        @self.pause.on_click
        def _(_: viser.GuiEvent) -> None:
            with contextlib.suppress(ConflictError):  # a real crane (disabled: see below)
                rt.resume() if rt.paused else rt.pause()

        self.step_once.on_click(lambda _: self.step_paused())
        self.speed.on_update(lambda _: self.set_speed(self.speed.value))

        @self.restart.on_click
        def _(_: viser.GuiEvent) -> None:
            with contextlib.suppress(ConflictError):  # a trial's lock (the gate says so)
                rt.reset()

        if isinstance(self.server, viser.ViserServer):  # (a page's panel: its app says)
            self.server.on_client_disconnect(lambda c: rt.disconnect(f"viser:{c.client_id}"))

    def refresh_text(self) -> None:
        if self.participant:
            return
        rt = self.rt
        blind = rt.blind
        for box in self.shape_boxes.values():
            box.visible = not blind
        if blind:  # the operator must not learn the condition from any surface
            self.shaper_text.content = "_Blind study trial: shaping is hidden._"
            return
        lines = []
        for axis in ("bridge", "trolley", "hoist"):
            sh = rt.shaper(axis)
            if len(sh["times"]) > 1:
                what = f"{user_code(short_spec(sh['label']))}, {sh['duration_s']:.2f} s"
            else:
                what = "no shaper"
            state = "on" if sh["enabled"] else "**off**"
            kind = " (follows the modes)" if sh.get("follow") else (
                " (custom, fixed)" if len(sh["times"]) > 1 else "")  # fmt: skip
            lines.append(f"- {axis}: {state}: {what}{kind}")
        self.shaper_text.content = "\n".join(lines)

    def update_readout(self, snap: Snapshot, window: np.ndarray | None = None) -> None:
        """window: live_window(rt), if the caller has it already."""
        if self.participant:
            return
        modes = ", ".join(f"{f:.3f}" for f in snap.modes_hz)
        t = snap.tensions_n
        a = snap.angles_deg
        p = snap.pendant
        status = snap.status
        flag = " **E-STOP LATCHED**" if snap.estop else ""
        if status != "ok":
            flag += f" **FAULT: {status} (Crane > Reset crane)**"
        now = time.monotonic()
        self._rate.append((now, snap.time))
        old = next((r for r in reversed(self._rate) if now - r[0] >= 1.0), None)  # 1 s back
        rtf = "-" if old is None else f"{(snap.time - old[1]) / (now - old[0]):.2f}x real time"
        if snap.paused:
            rtf = "paused"
        hist = live_window(self.rt) if window is None else window
        sway = hist[hist[:, COLUMN["t"]] >= hist[-1, COLUMN["t"]] - SWAY_S] if len(hist) else hist
        ang = sway[:, [COLUMN[k] for k in ANGLE_COLUMNS]]
        pp = np.ptp(ang, axis=0) if sway.shape[0] > 1 else np.zeros(4)
        self.readout.content = (
            f"t = {snap.time:.1f} s ({rtf}), status `{status}`{flag}\n\n"
            f"sway p-p, last {SWAY_S:g} s: phi {pp[0]:.2f} / {pp[1]:.2f} deg, "
            f"theta {pp[2]:.2f} / {pp[3]:.2f} deg (hook 1 / 2)\n\n"
            f"modes (Hz): {modes}\n\n"
            f"tensions: {t[0]:.1f} N, {t[1]:.1f} N\n\n"
            f"phi {a['phi_1']:+.2f} / {a['phi_2']:+.2f} deg, theta {a['theta_1']:+.2f} / "
            f"{a['theta_2']:+.2f} deg, twist {a['gamma']:+.2f} deg\n\n"
            f"mode `{p.mode}`, pushes {p.button_pushes}, held {', '.join(p.held) or '-'}"
        )

    def update_plots(self, window: np.ndarray | None = None) -> None:
        """window: live_window(rt), if the caller has it already."""
        if self.participant:
            return
        hist = live_window(self.rt) if window is None else window
        if hist.shape[0] < 2:
            return
        t = hist[:, COLUMN["t"]]
        ang = hist[:, [COLUMN[k] for k in ANGLE_COLUMNS]]
        half = angle_range(float(np.max(np.abs(ang))))
        if half != self._angle_half:  # the scale follows the swing, never below +/- 5 deg
            self._angle_half = half
            self.angle_plot.scales = y_scales((-half, half))
        self.angle_plot.data = (t, *ang.T)
        self._log_read, new = self.rt.pendant_events(self._log_read)
        self._log_read += len(new)
        self._marks.extend((e.sim_time, MARK_OF[e.action]) for e in new if e.action in MARK_OF)
        self.vel_plot.data = (t, *[hist[:, COLUMN[f"{ch}_v"]] for ch in CHANNELS],
                              *event_marks(t, list(self._marks), self._v_top))  # fmt: skip

    def step_paused(self) -> None:
        """While paused: one look at the next tenth of a second, then still again."""
        if self.rt.paused:  # (a real crane never pauses)
            self.rt.advance(STEP_S)

    def set_speed(self, text: str) -> None:
        try:
            self.rt.set_time_scale(float(text.rstrip("x")))
        except ConflictError:  # a trial's lock: show the scale that stands
            if (now := f"{self.rt.time_scale:g}x") in SPEEDS:
                self.speed.value = now

    def export_csv(self, event: viser.GuiEvent) -> None:
        if event.client is not None:
            rows = live_csv(self.rt.history(EXPORT_S))
            event.client.send_file_download("dualhoist-live.csv", rows, save_immediately=True)
