"""The FastAPI application (REST + OpenAPI at /docs)."""

from __future__ import annotations

from fastapi import FastAPI

from . import __version__


def create_app() -> FastAPI:
    """Build the REST app. Later resources attach their routers here."""
    app = FastAPI(title="dualhoist", version=__version__, description="Dual-hoist crane API")

    @app.get("/api/health")
    def health() -> dict:
        return {"status": "ok", "version": __version__}

    return app
