"""The viser Study tab: widgets over the study session service (app.study.session).

Participant id and protocol make a session; *Start next trial* loads the trial on the
live crane; the monitor runs on the physics thread until the laser marks settle in
the target (or *Abort trial*). REST drives the same session (/api/study/...), and
this tab redraws whichever surface made the change. With *Blind* on, the condition
is not shown.
"""

from __future__ import annotations

import io
import sys
import traceback
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import viser

from app.infra.storage import Store
from app.live.runtime import ConflictError, Runtime
from app.study.export import write_csv
from app.study.protocols import MAX_PRACTICE_S, PRACTICE_S
from app.study.session import StudySession, StudySlot
from app.viser.replay import ReplayPanel
from app.viser.text import user_text


def _said_if_failed(job: Future) -> None:
    """A redraw that raised says so on stderr (a pool's future keeps it silent): the
    panel would otherwise just stop following the session."""
    exc = None if job.cancelled() else job.exception()
    if exc is not None:
        traceback.print_exception(exc, file=sys.stderr)


class StudyPanel:
    def __init__(
        self,
        server: viser.ViserServer,
        rt: Runtime,
        store: Store,
        scene,
        slot: StudySlot | None = None,
        jobs: ThreadPoolExecutor | None = None,
    ) -> None:
        self.server, self.rt, self.store, self.scene = server, rt, store, scene
        self._own_jobs = jobs is None
        self.jobs = jobs or ThreadPoolExecutor(1, thread_name_prefix="dualhoist-study")
        self.slot = slot or StudySlot(rt, store)
        gui = server.gui
        gui.add_markdown(
            "The participant drives from **/participant** on this server's address: the "
            "scene and the pendant, with no tab a condition could be read from."
        )
        self.participant = gui.add_text("Participant", "P01")
        self.protocol = gui.add_dropdown("Protocol", ("cbo", "mbo", "pmbt"), initial_value="cbo")
        self.seed = gui.add_number("Seed", 1, step=1)
        self.blind = gui.add_checkbox("Blind (hide condition)", True)
        # the thesis gave about two minutes of each setting before the recorded trials
        self.practice_s = gui.add_number("Practice per setting (s)", PRACTICE_S, min=0,
                                         max=MAX_PRACTICE_S, step=10)  # fmt: skip
        self.new = gui.add_button("New session")
        self.status = gui.add_markdown(
            "No session yet: enter a participant and press *New session*."
        )
        self.start = gui.add_button("Start next trial", color="green", disabled=True)
        self.abort = gui.add_button("Abort trial", color="red", disabled=True)
        self.end = gui.add_button(
            "End session", disabled=True, hint="aborts a running trial; the blind ends with it"
        )
        self.notes = gui.add_text("Notes", "")
        self.results = gui.add_markdown("")
        # no label (it read "study" under the tab's title); shown with a finished session's results
        self.figure = gui.add_image(np.full((10, 10, 3), 255, np.uint8), label=None,
                                    visible=False)  # fmt: skip
        # the figure is small in the panel: open it full size, or take it away
        self.full = gui.add_button("Open figure full size", icon=viser.Icon.MAXIMIZE,
                                   visible=False)  # fmt: skip
        self.downloads = {
            fmt: gui.add_button(label, icon=viser.Icon.DOWNLOAD, visible=False)
            for fmt, label in (("png", "Figure PNG"), ("svg", "Figure SVG"),
                               ("csv", "Trials CSV"))
        }  # fmt: skip
        self.full.on_click(lambda e: self._send(e, "png", save=False))
        for fmt, btn in self.downloads.items():
            btn.on_click(lambda e, fmt=fmt: self._send(e, fmt, save=True))
        self.replay = ReplayPanel(gui, rt, store, scene, self._session_trials)
        self.finishing: Future | None = None  # the last redraw after a change
        self._course_drawn: tuple | None = None  # (study, trial index) whose posts are up
        self._form_for: int | None = None  # the session the form last took its fields from
        self._shown_for: int | None = None  # the session whose results the tab shows
        self.new.on_click(lambda _: self._new_session())
        self.start.on_click(lambda _: self._start_trial())
        self.abort.on_click(lambda _: self._abort())
        self.end.on_click(lambda _: self._end())
        self.notes.on_update(lambda _: self._notes())
        self.slot.listeners.append(self._session_changed)
        rt.add_observer(self._show_contacts)

    @property
    def session(self) -> StudySession | None:
        return self.slot.current

    def _session_trials(self) -> list[dict]:
        s = self.session
        return [] if s is None else self.store.trials(s.study_id)

    # -- one-line calls into the service ----------------------------------------------
    def _new_session(self) -> None:
        try:
            self.slot.create(
                self.protocol.value,
                self.participant.value,
                int(self.seed.value),
                bool(self.blind.value),
                practice_s=float(self.practice_s.value),
            )
        except (ValueError, ConflictError) as exc:
            self.status.content = f"**{user_text(exc)}**"

    def _start_trial(self) -> None:
        if self.session is None:
            return
        try:
            # the posts come with the session's event, as for a trial started over REST
            self.session.start_next()
        except (ConflictError, ValueError) as exc:
            self.status.content = f"**Cannot start the trial:** {user_text(exc)}"

    def _abort(self) -> None:
        if self.session is not None:
            self.session.abort()

    def _send(self, event: viser.GuiEvent, fmt: str, save: bool) -> None:
        """The shown session's figure (png, svg) or trials (csv) to the page that asked:
        saved at once, or (save=False) a link that opens it in a tab of its own."""
        from app.figures.study import study_bytes

        s = self.session
        if s is None or event.client is None:
            return
        trials = self.store.trials(s.study_id)
        if fmt == "csv":
            buf = io.StringIO()
            write_csv(buf, trials)
            data = buf.getvalue().encode()
        else:
            data = study_bytes(trials, fmt)
        name = f"dualhoist-study-{s.study_id}.{fmt}"
        event.client.send_file_download(name, data, save_immediately=save)

    def _end(self) -> None:
        if self.session is not None:
            self.session.end()

    def _notes(self) -> None:
        if self.session is not None:
            try:
                self.session.set_notes(self.notes.value)
            except ValueError as exc:
                self.status.content = f"**{user_text(exc)}**"

    # -- redraws -------------------------------------------------------------------------
    def _show_contacts(self, rt: Runtime) -> None:
        s = self.session
        if s is not None and s.running:
            self.scene.show_contacts(s.monitor.contacts)

    def _session_changed(self, session: StudySession) -> None:
        # the buttons at once (a trial that runs must not be startable again, whatever
        # the pool is busy with); the text and figures, slower, on the pool (this is
        # called on the physics thread at a trial's end)
        if session is not self.session:
            return  # a session that ended because a new one began: nothing of it shows
        if session.study_id != self._shown_for:  # sealed: the last one's outcome goes now
            self._shown_for = session.study_id
            self.results.content = ""
            self._figure_shown(False)
            self.status.content = f"New session for {user_text(session.participant)}."
        self._buttons(session)
        self._course(session)
        self.finishing = self.jobs.submit(self._redraw, session)
        self.finishing.add_done_callback(_said_if_failed)

    def _course(self, s: StudySession) -> None:
        """A trial that starts, from any surface, puts its posts and target in the scene."""
        key = (s.study_id, s.index)
        if s.running and self._course_drawn != key:
            self._course_drawn = key
            self.scene.show_course(s.course, s.monitor.spec.distance)

    def _buttons(self, s: StudySession) -> None:
        self.abort.disabled = not s.running
        self.start.disabled = s.running or s.complete or s.ended
        self.end.disabled = s.ended

    def _redraw(self, s: StudySession) -> None:
        if s is not self.session:
            return  # a newer session's redraw follows
        self.blind.value = s.blind
        if s.study_id != self._form_for:  # a new session, from any surface: the form says
            self._form_for = s.study_id  # whose (once: later typing for the next one stays)
            self.participant.value = s.participant
            if s.protocol.name in self.protocol.options:
                self.protocol.value = s.protocol.name
            self.seed.value = s.seed
        self._buttons(s)
        self.replay.refresh()
        r = s.last_result
        if r is not None:
            ct = r["completion_time_s"]
            self.results.content = (
                f"Last trial: **{r['status']}**"
                + (f", {ct:.1f} s" if ct is not None else "")
                + f", {r['collisions']} collisions, {r['button_pushes']} pushes"
            )
        if s.running:
            self.status.content = (
                "Trial running: drive the payload between the posts into the target."
                f" (condition: {s.condition(s.monitor.spec)})"
            )
        elif s.complete:
            self.status.content = f"Session complete: {len(s.trials)} trials."
            self._show_results(s)
        elif s.ended:
            self.status.content = f"Session ended after {s.index} of {len(s.trials)} trials."
            self._show_results(s)
        else:
            spec = s.next_trial()
            # (the setting shows only in the condition below: hidden when blind)
            kind = (f"practice ({s.practice.left(spec):.0f} s left in this setting)"
                    if spec.practice else f"trial {s.index + 1}/{len(s.trials)}")  # fmt: skip
            self.status.content = (
                f"Next: **{kind}**, bridge move {spec.distance:.2f} m, payload "
                f"{spec.payload_mass:g} kg, condition {s.condition(spec)}, "
                f"pendant {s.protocol.pendant_mode}."
            )

    def _show_results(self, s: StudySession) -> None:
        from app.figures.study import study_image

        st = s.results()
        c = st["conditions"]
        lines = []
        for cond in ("unshaped", "shaped"):
            ct = c[cond]["completion_time_s"]
            if ct["n"]:
                lines.append(f"- {cond}: {ct['mean']:.1f} +/- {ct['sd']:.1f} s (n={ct['n']})")
        a, mm = st["anova"], st["mixed_model"]
        if lines:
            lines.append(
                f"- ANOVA: F({a['df'][0]},{a['df'][1]}) = {a['F']:.1f}, p = {a['p']:.2g}"
                if a["F"] is not None else f"- ANOVA: undefined ({a['undefined']})"
            )  # fmt: skip
            lines.append(
                f"- mixed model: shaping {mm['effect']:+.1f} +/- {mm['se']:.1f} s"
                if mm["effect"] is not None else f"- mixed model: {mm['undefined']}"
            )  # fmt: skip
        trials = self.store.trials(s.study_id)
        image = study_image(trials)
        if s is not self.session:  # a new session began while this one was drawn
            return
        self.results.content = "\n".join(lines) or "no completed trials"
        self.figure.image = image
        self._figure_shown(bool(trials))

    def _figure_shown(self, shown: bool) -> None:
        for handle in (self.figure, self.full, *self.downloads.values()):
            handle.visible = shown

    def close(self) -> None:
        self.replay.close()
        self.rt.remove_observer(self._show_contacts)
        if self._session_changed in self.slot.listeners:
            self.slot.listeners.remove(self._session_changed)
        if self._own_jobs:
            self.jobs.shutdown(wait=True, cancel_futures=True)
