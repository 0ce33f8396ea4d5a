"""The viser side: server, scene and panel, and the thread that keeps them current."""

from __future__ import annotations

import asyncio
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
from app.viser.drive_panel import live_window
from app.viser.origin_gate import access_checked
from app.viser.page import Page, Shared
from app.viser.roles import PARTICIPANT, page_role
from app.viser.scene import CraneScene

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
        label: str = "dualhoist",
    ) -> None:
        """designs: the child-process runner the REST API uses (shared, so the panel's
        maps and REST designs take turns on the same workers); label: the page's title."""
        self.rt = rt
        # a foreign page must not reach the pendant buttons through viser's websocket
        with access_checked(access or AccessPolicy()):
            self.server = viser.ViserServer(host=host, port=port, label=label)
        self.scene = CraneScene(self.server, rt.config)
        # no image-based lighting: its environment map is prefiltered on every page load
        # (about 5 s of a software-WebGL page's 9); a hemisphere light lights the faces
        # the directional lights miss instead
        self.server.scene.configure_environment_map(None)
        self.server.scene.add_light_hemisphere(
            "/light/sky", sky_color=(255, 255, 255), ground_color=(110, 110, 120), intensity=2.0
        )
        # no shadow maps: a software-WebGL page (no GPU: VMs, CI, remote desktops) renders
        # every frame twice as fast without them (a chromium trace here: the frame's
        # readback 216 -> 107 ms; an idle Design tab 41 -> 32 % of a core); the laser
        # dots already mark each hook's place on the floor
        self.server.scene.configure_default_lights(cast_shadow=False)
        self.server.gui.configure_theme(control_width="large")
        # one bounded pool for the panels' slow jobs (robustness, try it, study redraws)
        self.jobs = ThreadPoolExecutor(2, thread_name_prefix="dualhoist-panel")
        self.sysid = sysid or LiveRuns(rt)
        self._shared = Shared(rt, store, self.scene, self.jobs, designs or DesignRunner(),
                              self.sysid, study or StudySlot(rt, store))  # fmt: skip
        # every page its own panels (issue 32), built as it connects
        self._pages: dict[int, Page] = {}
        self._pages_lock = threading.Lock()
        self._page_ready = threading.Condition(self._pages_lock)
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
        async def _(client: viser.ClientHandle) -> None:
            # async: on the connection's own task, where the access gate noted whose page
            # it is (app/viser/roles.py); the panels are built off the event loop
            role = page_role.get()
            await asyncio.get_running_loop().run_in_executor(None, self._open, client, role)

        @self.server.on_client_disconnect
        def _(client: viser.ClientHandle) -> None:
            rt.disconnect(f"viser:{client.client_id}")  # its holds end now, not at lease end
            with self._pages_lock:
                page = self._pages.pop(client.client_id, None)
                if not self._pages:
                    self._watched.clear()  # the last page closed: nothing to draw for
            if page is not None:
                page.close()

    def _open(self, client: viser.ClientHandle, role: str) -> None:
        page = Page(client, self._shared, role)
        if page.role != PARTICIPANT:
            d = page.drive

            @d.tensions.on_update
            def _(_: viser.GuiEvent) -> None:  # the scene is every page's
                self.scene.show_tensions(bool(d.tensions.value))

            @d.view.on_update
            def _(_: viser.GuiEvent) -> None:  # this page's camera
                camera.apply(client, camera.view(d.view.value, self.rt.config, self._com()))

        camera.apply(client, camera.view(camera.VIEWS[0], self.rt.config, self._com()))
        with self._pages_lock:
            if client.client_id not in {c for c in self.server.get_clients()}:
                gone = True  # closed while its panels were being built
            else:
                gone = False
                self._pages[client.client_id] = page
                self._watched.set()  # the publisher draws again, from the crane as it is now
                self._page_ready.notify_all()
        if gone:
            page.close()

    def pages(self) -> list[Page]:
        """The open pages, oldest first."""
        with self._pages_lock:
            return list(self._pages.values())

    def newest_design(self):  # noqa: ANN201 - a DesignPanel or None
        """The Design tab of the page opened last (a participant's has none)."""
        with self._pages_lock:
            designs = [p.design for p in self._pages.values() if p.design is not None]
        return designs[-1] if designs else None

    def wait_for_pages(self, n: int, timeout: float) -> list[Page]:
        """The open pages once there are at least n (or at the timeout)."""
        with self._page_ready:
            self._page_ready.wait_for(lambda: len(self._pages) >= n, timeout)
            return list(self._pages.values())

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
                    for page in self.pages():
                        page.drive.refresh_text()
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
                    pages = self.pages()
                    followed = [p for p in pages if p.role != PARTICIPANT
                                and p.drive.view.value == camera.VIEWS[2]]  # fmt: skip
                    if followed:  # those pages' cameras follow the payload
                        cam = camera.view(camera.VIEWS[2], self._config, self._com())
                        for page in followed:
                            camera.apply(page.client, cam)
                    if t0 - last_plot >= 1.0 / PLOT_HZ:
                        readers = [p for p in pages if p.role != PARTICIPANT]
                        window = live_window(self.rt) if readers else None  # read once
                        for page in readers:  # each page's own readout and plots,
                            with page.client.atomic():  # sent as one (one wake of viser)
                                page.drive.update_readout(snap, window)
                                page.drive.update_plots(window)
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
        with self._pages_lock:
            pages, self._pages = list(self._pages.values()), {}
        for page in pages:
            page.close()
        self.jobs.shutdown(wait=True, cancel_futures=True)
        self.server.stop()
