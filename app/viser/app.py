"""The viser side: server, scene and panel, and the thread that keeps them current."""

from __future__ import annotations

import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import viser

from app.design.jobs import DesignRunner
from app.infra.access import AccessPolicy
from app.infra.storage import Store
from app.infra.thread_name import name_this_thread
from app.live.runtime import Runtime
from app.study.session import StudySlot
from app.sysid.live import LiveRuns
from app.viser import camera
from app.viser.design_panel import DesignPanel
from app.viser.drive_panel import ControlPanel
from app.viser.identify_panel import IdentifyPanel
from app.viser.origin_gate import access_checked
from app.viser.scene import CraneScene
from app.viser.study_panel import StudyPanel

SCENE_HZ = 30.0
PLOT_HZ = 5.0


class ViserApp:
    def __init__(
        self,
        rt: Runtime,
        store: Store,
        host: str = "127.0.0.1",
        port: int = 8080,
        sysid: LiveRuns | None = None,
        study: StudySlot | None = None,
        access: AccessPolicy | None = None,
        designs: DesignRunner | None = None,
    ) -> None:
        """designs: the child-process runner the REST API uses (shared, so the panel's
        maps and REST designs take turns on the same workers)."""
        self.rt = rt
        # a foreign page must not reach the pendant buttons through viser's websocket
        with access_checked(access or AccessPolicy()):
            self.server = viser.ViserServer(host=host, port=port, label="dualhoist")
        self.scene = CraneScene(self.server, rt.config)
        # no image-based lighting: its environment map is prefiltered on every page load
        # (about 5 s of a software-WebGL page's 9); a hemisphere light lights the faces
        # the directional lights miss instead
        self.server.scene.configure_environment_map(None)
        self.server.scene.add_light_hemisphere(
            "/light/sky", sky_color=(255, 255, 255), ground_color=(110, 110, 120), intensity=2.0
        )
        self.server.gui.configure_theme(control_width="large")
        # one bounded pool for the panels' slow jobs (robustness, try it, study redraws)
        self.jobs = ThreadPoolExecutor(2, thread_name_prefix="dualhoist-panel")
        self.sysid = sysid or LiveRuns(rt)
        tabs = self.server.gui.add_tab_group()
        with tabs.add_tab("Drive", viser.Icon.STEERING_WHEEL):
            self.panel = ControlPanel(self.server, rt)
        with tabs.add_tab("Design", viser.Icon.WAVE_SINE):
            self.design = DesignPanel(self.server, rt, store, self.jobs, designs, self.sysid)
        with tabs.add_tab("Study", viser.Icon.USERS):
            self.study = StudyPanel(self.server, rt, store, self.scene, study, self.jobs)
        with tabs.add_tab("Identify", viser.Icon.RADAR):
            self.identify = IdentifyPanel(self.server, rt, self.sysid)
        self._config = rt.config
        self._config_changed = threading.Event()  # set by the owner's ConfigChanged event
        self._unsubscribe = rt.subscribe(self._on_event)
        self._running = True
        self._watched = threading.Event()  # a page is open (set on connect)
        self.frames = 0
        self.errors = 0  # frames that raised (the loop goes on; the first of a kind is told)
        self.last_error = ""
        self._thread = threading.Thread(target=self._loop, name="dualhoist-scene", daemon=True)
        self._thread.start()

        @self.server.on_client_connect
        def _(client: viser.ClientHandle) -> None:
            camera.apply(client, camera.view(self.panel.view.value, rt.config, self._com()))
            self._watched.set()  # the publisher draws again, from the crane as it is now

        @self.server.on_client_disconnect
        def _(client: viser.ClientHandle) -> None:
            if not any(c != client.client_id for c in self.server.get_clients()):
                self._watched.clear()  # the last page closed: nothing to draw for

        @self.panel.tensions.on_update
        def _(_: viser.GuiEvent) -> None:
            self.scene.show_tensions(bool(self.panel.tensions.value))

        @self.panel.view.on_update
        def _(_: viser.GuiEvent) -> None:  # every open page takes the preset
            cam = camera.view(self.panel.view.value, rt.config, self._com())
            for client in self.server.get_clients().values():
                camera.apply(client, cam)

    def _on_event(self, ev) -> None:
        if ev.kind == "config":  # the scene redraws on its own thread, not the publisher's
            self._config_changed.set()

    def _com(self) -> np.ndarray | None:
        snap = self.rt.snapshot()
        return None if snap is None else np.asarray(snap.payload.com, float)

    @property
    def port(self) -> int:
        return self.server.get_port()

    def _loop(self) -> None:
        name_this_thread("dh-scene")
        last_plot = 0.0
        last_seq = -1
        while self._running:
            t0 = time.monotonic()
            try:
                if self._config_changed.is_set():
                    self._config_changed.clear()
                    self._config = self.rt.config
                    self.scene.set_config(self._config)
                    self.panel.refresh_text()
                if not self._watched.is_set():
                    # no page open: no frame, no plot (issue 32: an idle server's scene
                    # thread cost 6-7 % of a core drawing for nobody). A page's connect
                    # wakes us; a configuration change is still taken within a second
                    self._watched.wait(1.0)
                    last_seq = -1  # the first frame for a new page: the crane now
                    continue
                seq = self.rt.snapshot_seq
                if seq != last_seq:
                    last_seq = seq
                    snap = self.rt.snapshot()
                    self.scene.update(snap)
                    self.frames += 1
                    if self.panel.view.value == camera.VIEWS[2]:  # follow the payload
                        cam = camera.view(camera.VIEWS[2], self._config, self._com())
                        for client in self.server.get_clients().values():
                            camera.apply(client, cam)
                    if t0 - last_plot >= 1.0 / PLOT_HZ:
                        self.panel.update_readout(snap)
                        self.panel.update_plots()
                        last_plot = t0
            except Exception as exc:  # keep drawing whatever one frame did; say it once
                self.errors += 1
                if repr(exc) != self.last_error:
                    self.last_error = repr(exc)
                    print(f"dualhoist scene: {exc!r}", file=sys.stderr, flush=True)
            time.sleep(max(0.0, 1.0 / SCENE_HZ - (time.monotonic() - t0)))

    @property
    def watched(self) -> bool:
        """A page is open: the publisher draws."""
        return self._watched.is_set()

    def stop(self) -> None:
        self._running = False
        self._unsubscribe()
        self._thread.join(timeout=2)
        self.design.close()
        self.panel.close()
        self.study.close()
        self.jobs.shutdown(wait=True, cancel_futures=True)
        self.server.stop()
