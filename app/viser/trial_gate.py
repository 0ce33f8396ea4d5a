"""A panel's controls that would change a study trial's condition (apply a shaper,
switch shaping, pendant mode, steps, time scale, reset): disabled from the trial's load
to its end or abort, with the reason beside them. Every open page has its own gate, and
each hears the trial's event: every page shows the lock at once. The runtime refuses the
change anyway (app.live.trial_lock); this only spares the user a refusal."""

from __future__ import annotations

from collections.abc import Callable

import viser

from app.live.runtime import Runtime
from app.viser.text import user_text

LOCK_NOTE = (
    "**Locked by {name}** ({state}): its condition (shapers, shaping, configuration, "
    "time scale, pendant mode, steps) stays as the protocol set it until the trial "
    "ends or is aborted."
)


class TrialGate:
    def __init__(self, rt: Runtime, gui: viser.GuiApi, what: str = "") -> None:
        """Put the note where it is created; `what` says what still works (e.g. design)."""
        self._rt = rt
        self._what = what
        self._guarded: list[tuple[object, Callable[[], bool]]] = []
        self.note = gui.add_markdown("", visible=False)
        self._unsubscribe = rt.subscribe(self._on_event)
        self.refresh()

    @property
    def locked(self) -> bool:
        return self._rt.trial_locked

    def guard(self, handle, own: Callable[[], bool] = lambda: False) -> None:
        """Disable handle while a trial holds the lock, or while own() says so."""
        self._guarded.append((handle, own))
        handle.disabled = self.locked or own()

    def refresh(self) -> None:
        """Set every guarded handle (a panel calls it when its own reason changes)."""
        locked = self.locked
        for handle, own in self._guarded:
            handle.disabled = locked or own()
        t = self._rt.trial
        if locked and t is not None:
            text = LOCK_NOTE.format(name=user_text(t.name or "a study trial"), state=t.state)
            self.note.content = text + (f" {self._what}" if self._what else "")
        self.note.visible = locked

    def _on_event(self, ev) -> None:
        if ev.kind == "trial":
            self.refresh()

    def close(self) -> None:
        self._unsubscribe()
