"""The viser Study tab: run operator studies on the live crane.

Participant id and protocol make a session (its trial list seeded and stored); each
trial puts the crane at the course start with that trial's payload, shaping and
pendant mode, then the trial monitor runs in the physics thread until the laser
marks settle in the target (or the experimenter aborts). With "blind" on, the
condition is not shown.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from app.live.runtime import ConflictError, Runtime
from app.storage import Store
from app.study.course import Course
from app.study.protocols import load_protocol, protocol_shapers, study_config
from app.study.trials import TrialMonitor


class StudyPanel:
    def __init__(self, server: viser.ViserServer, rt: Runtime, store: Store, scene) -> None:
        self.server, self.rt, self.store, self.scene = server, rt, store, scene
        self.course = Course()
        gui = server.gui
        self.participant = gui.add_text("Participant", "P01")
        self.protocol = gui.add_dropdown("Protocol", ("cbo", "mbo", "pmbt"), initial_value="cbo")
        self.seed = gui.add_number("Seed", 1, step=1)
        self.blind = gui.add_checkbox("Blind (hide condition)", True)
        self.new = gui.add_button("New session")
        self.status = gui.add_markdown(
            "No session yet: enter a participant and press *New session*."
        )
        self.start = gui.add_button("Start next trial", color="green", disabled=True)
        self.abort = gui.add_button("Abort trial", color="red", disabled=True)
        self.notes = gui.add_text("Notes", "")
        self.results = gui.add_markdown("")
        self.figure = gui.add_image(np.full((10, 10, 3), 255, np.uint8), label="study")
        self.trials: list = []
        self.index = 0
        self.study_id: int | None = None
        self.monitor: TrialMonitor | None = None
        self._lock = threading.Lock()
        self.new.on_click(lambda _: self._new_session())
        self.start.on_click(lambda _: self._start_trial())
        self.abort.on_click(lambda _: self._abort())

    def _new_session(self) -> None:
        try:
            proto = load_protocol(self.protocol.value, int(self.seed.value))
        except ValueError as exc:
            self.status.content = f"**{exc}**"
            return
        pid = self.participant.value.strip() or "anonymous"
        self.store.add_participant(pid)
        self.proto = proto
        self.study_id = self.store.add_study(proto.name, proto.to_dict(), int(self.seed.value))
        self.trials = proto.trial_list(0, int(self.seed.value))
        self.index = 0
        self.start.disabled = False
        self._show_next()

    def _condition(self, spec) -> str:
        return "hidden (blind)" if self.blind.value else spec.setting

    def _show_next(self) -> None:
        if self.index >= len(self.trials):
            self.status.content = f"Session complete: {len(self.trials)} trials."
            self.start.disabled = True
            self._show_results()
            return
        spec = self.trials[self.index]
        kind = "practice" if spec.practice else f"trial {self.index + 1}/{len(self.trials)}"
        self.status.content = (
            f"Next: **{kind}**, bridge move {spec.distance:.2f} m, payload "
            f"{spec.payload_mass:g} kg, condition {self._condition(spec)}, "
            f"pendant {self.proto.pendant_mode}."
        )

    def _start_trial(self) -> None:
        if self.monitor is not None and self.monitor.state in ("ready", "running"):
            self.status.content += "\n\n_a trial is running_"
            return
        spec = self.trials[self.index]
        rt = self.rt
        cfg = study_config(spec.payload_mass).replace(
            start_x=self.course.start_x, start_y=self.course.start_y
        )
        try:
            rt.load_trial(
                cfg,
                protocol_shapers(self.proto, cfg),
                spec.shaped,
                self.proto.pendant_mode,
                spec.distance,
                blind=bool(self.blind.value),
            )
        except (ConflictError, ValueError) as exc:
            self.status.content = f"**Cannot start the trial:** {exc}"
            return
        number = (
            sum(1 for s in self.trials[: self.index + 1] if not s.practice)
            if not spec.practice
            else 0
        )
        self.monitor = TrialMonitor(
            rt,
            self.course,
            spec,
            number=number,
            participant=self.participant.value,
            study_id=self.study_id,
            store=self.store,
        )
        self.monitor.notes = self.notes.value
        self.scene.show_course(self.course, spec.distance)
        rt.add_observer(self._observe)
        self.abort.disabled = False
        self.status.content = (
            "Trial running: drive the payload between the posts into the target."
            f" (condition: {self._condition(spec)})"
        )

    def _observe(self, rt: Runtime) -> None:
        mon = self.monitor
        if mon is None:
            return
        state = mon.update()
        self.scene.show_contacts(mon.contacts)
        if state in ("done", "aborted"):
            rt.remove_observer(self._observe)
            threading.Thread(target=self._finished, daemon=True).start()

    def _finished(self) -> None:
        r = self.monitor.result
        self.abort.disabled = True
        ct = r["completion_time_s"]
        self.results.content = (
            f"Last trial: **{r['status']}**"
            + (f", {ct:.1f} s" if ct is not None else "")
            + f", {r['collisions']} collisions, {r['button_pushes']} pushes"
        )
        self.index += 1
        self._show_next()

    def _abort(self) -> None:
        if self.monitor is not None:
            self.monitor.abort("aborted by the experimenter")

    def _show_results(self) -> None:
        from app.study.figures import study_image
        from app.study.stats import study_statistics

        trials = self.store.trials(self.study_id)
        st = study_statistics(trials)
        c = st["conditions"]
        lines = []
        for cond in ("unshaped", "shaped"):
            ct = c[cond]["completion_time_s"]
            if ct["n"]:
                lines.append(f"- {cond}: {ct['mean']:.1f} +/- {ct['sd']:.1f} s (n={ct['n']})")
        self.results.content = "\n".join(lines) or "no completed trials"
        self.figure.image = study_image(trials)
