"""One open page's own panels (issue 32): built when it connects, closed when it goes.

Each browser page gets its own Drive, Design, Study and Identify tabs (viser's
client-scoped GUI), so what one person edits shows on their page only. What is shared is
the crane: its state reaches every page's panels by the owner's events (an applied
design, a latched e-stop, a trial's lock), and the 3D scene is one for all. A
participant's page (`/participant`) has the Drive tab's pendant and nothing else: no
Design, Study or Identify tab, no shaping switch or readout, so a blind condition cannot
leak through a panel.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import viser

from app.design.jobs import DesignRunner
from app.infra.storage import Store
from app.live.runtime import Runtime
from app.study.session import StudySlot
from app.sysid.live import LiveRuns
from app.viser.design_panel import DesignPanel
from app.viser.drive_panel import ControlPanel
from app.viser.identify_panel import IdentifyPanel
from app.viser.roles import PARTICIPANT
from app.viser.scene import CraneScene
from app.viser.study_panel import StudyPanel


@dataclass(frozen=True)
class Shared:
    """What every page's panels share: the one crane and its services."""

    rt: Runtime
    store: Store
    scene: CraneScene
    jobs: ThreadPoolExecutor
    designs: DesignRunner | None
    sysid: LiveRuns
    study: StudySlot | None


class Page:
    def __init__(self, client: viser.ClientHandle, shared: Shared, role: str) -> None:
        self.client, self.role = client, role
        s = shared
        self.design: DesignPanel | None = None
        self.study: StudyPanel | None = None
        self.identify: IdentifyPanel | None = None
        tabs = client.gui.add_tab_group()
        with tabs.add_tab("Drive", viser.Icon.STEERING_WHEEL):
            self.drive = ControlPanel(client, s.rt, participant=role == PARTICIPANT)
        if role == PARTICIPANT:
            return
        with tabs.add_tab("Design", viser.Icon.WAVE_SINE):
            self.design = DesignPanel(client, s.rt, s.store, s.jobs, s.designs, s.sysid)
        with tabs.add_tab("Study", viser.Icon.USERS):
            self.study = StudyPanel(client, s.rt, s.store, s.scene, s.study, s.jobs)
        with tabs.add_tab("Identify", viser.Icon.RADAR):
            self.identify = IdentifyPanel(client, s.rt, s.sysid)

    @property
    def client_id(self) -> int:
        return self.client.client_id

    def close(self) -> None:
        """The page went: its panels stop hearing the crane (their handles went with it)."""
        for panel in (self.drive, self.design, self.study, self.identify):
            if panel is not None:
                panel.close()
