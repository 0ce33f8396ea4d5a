"""The FastAPI application: REST, websocket, OpenAPI at /docs, static pages."""

from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline

from app import __version__
from app.api import (
    crane,
    design,
    identify,
    loop_watch,
    moves,
    pendant,
    shapers,
    stream,
    study,
    trials,
)
from app.api.body_limit import BodyLimit
from app.api.deps import conflict
from app.design.jobs import DesignRunner
from app.infra.access import AccessGuard, AccessPolicy
from app.infra.jsonsafe import json_safe
from app.infra.storage import Store
from app.live.runtime import Runtime
from app.live.trial_lock import ConflictError
from app.study.session import StudySlot
from app.sysid.live import LiveRuns

STATIC = Path(__file__).resolve().parents[2] / "static"


def _short_int(n: int) -> int | str:
    return n if abs(n) < 2**63 else f"{str(n)[:12]}... ({len(str(abs(n)))} digits)"


def create_app(
    runtime: Runtime | None = None,
    viser_url: str | None = None,
    store: Store | None = None,
    sysid: LiveRuns | None = None,
    study_slot: StudySlot | None = None,
    access: AccessPolicy | None = None,
    designs: DesignRunner | None = None,
    watch_loop: bool = False,
) -> FastAPI:
    """Build the REST app around a runtime and a store (fresh ones by default).

    `access` says who may drive: origins, loopback host names, a token (app.infra.access).
    `watch_loop`: the event loop tells the pendant when it runs on time, so a server
    stall does not lapse a heartbeating client's hold (app.api.loop_watch; `serve` has it
    on; tests that move the lease clock by hand leave it off).
    """

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI):
        task = asyncio.create_task(loop_watch.watch(app.state.runtime)) if watch_loop else None
        try:
            yield
        finally:
            if task is not None:
                task.cancel()

    # /docs and /redoc from the package's own copies of Swagger UI and ReDoc: a crane's
    # network has no internet, and FastAPI's default pages load them from a CDN
    app = FastAPIOffline(
        favicon_url="/favicon.ico",
        redoc_url=None,  # ReDoc fetches its own logo from its CDN: /docs is the one page
        title="dualhoist",
        version=__version__,
        description="Live dual-hoist bridge crane: pendant, state, configuration, shapers, moves.",
        lifespan=lifespan,
    )
    app.state.runtime = runtime or Runtime()
    app.state.viser_url = viser_url
    app.state.pages = None  # serve sets it: how many scene pages are open (panels built)
    app.state.sysid = sysid or LiveRuns(app.state.runtime)  # shared with the viser panel
    app.state.store = store or Store("data")
    # designs run in child processes, on a budget (shared with the Design tab's maps)
    app.state.designs = designs or DesignRunner()
    # the one study session, shared with the viser Study tab
    app.state.study = study_slot or StudySlot(app.state.runtime, app.state.store)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        # FastAPI quotes the bad input back; NaN, Infinity or a 400-digit number would
        # make that reply itself unserializable (a 500): quote them as null / text
        # (a body that is not UTF-8 comes back as bytes: quote it as text, not raw)
        encoders = {int: _short_int, bytes: lambda b: b.decode("utf-8", "replace")[:200]}
        detail = json_safe(jsonable_encoder(exc.errors(), custom_encoder=encoders))
        return JSONResponse({"detail": detail}, status_code=422)

    @app.exception_handler(ConflictError)
    async def conflicted(request: Request, exc: ConflictError) -> JSONResponse:
        # a route that does not catch it (pendant settings, reset): the same 409
        return JSONResponse({"detail": conflict(exc).detail}, status_code=409)

    @app.get("/api/health", tags=["crane"])
    def health() -> dict:
        rt = app.state.runtime
        return {
            # a latched fault (a slack cable, a numerical or internal error) is not ok
            "status": "fault" if rt.fault else "ok",
            "fault": rt.fault or None,
            "version": __version__,
            "sim_time": rt.sim_time,
            "viser": app.state.viser_url,
            "pages": app.state.pages() if app.state.pages else None,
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
    app.add_middleware(BodyLimit)  # inner: bodies are read only from allowed clients
    app.add_middleware(AccessGuard, policy=access or AccessPolicy())
    if STATIC.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC), name="static")

        @app.get("/", include_in_schema=False)
        def index() -> FileResponse:
            return FileResponse(STATIC / "index.html")

        @app.get("/favicon.ico", include_in_schema=False)
        def favicon() -> FileResponse:  # browsers ask for it whatever the page links
            return FileResponse(STATIC / "favicon.svg", media_type="image/svg+xml")

    return app
