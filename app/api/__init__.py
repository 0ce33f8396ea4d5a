"""The FastAPI application: REST, websocket, OpenAPI at /docs, static pages."""

from __future__ import annotations

from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

from app import __version__
from app.api import crane, design, identify, moves, pendant, shapers, stream, study, trials
from app.live.runtime import Runtime
from app.storage import Store
from app.study.session import StudySlot
from app.sysid.live import LiveRuns

STATIC = Path(__file__).resolve().parents[2] / "static"


def create_app(
    runtime: Runtime | None = None,
    viser_url: str | None = None,
    store: Store | None = None,
    sysid: LiveRuns | None = None,
    study_slot: StudySlot | None = None,
) -> FastAPI:
    """Build the REST app around a runtime and a store (fresh ones by default)."""
    app = FastAPI(
        title="dualhoist",
        version=__version__,
        description="Live dual-hoist bridge crane: pendant, state, configuration, shapers, moves.",
    )
    app.state.runtime = runtime or Runtime()
    app.state.viser_url = viser_url
    app.state.sysid = sysid or LiveRuns(app.state.runtime)  # shared with the viser panel
    app.state.store = store or Store("data")
    app.state.store.abort_running()  # trials a killed server left open
    # the one study session, shared with the viser Study tab
    app.state.study = study_slot or StudySlot(app.state.runtime, app.state.store)

    @app.get("/api/health", tags=["crane"])
    def health() -> dict:
        rt = app.state.runtime
        return {
            "status": "ok",
            "version": __version__,
            "sim_time": rt.sim_time,
            "viser": app.state.viser_url,
        }

    for r in (
        crane.router,
        pendant.router,
        shapers.router,
        moves.router,
        design.router,
        trials.router,
        stream.router,
        study.router,
        identify.router,
    ):
        app.include_router(r)
    if STATIC.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC), name="static")

        @app.get("/", include_in_schema=False)
        def index() -> FileResponse:
            return FileResponse(STATIC / "index.html")

    return app
