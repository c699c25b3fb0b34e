"""The FastAPI app factory: ``create_app(studio, settings)``; nothing happens at import."""

from __future__ import annotations

from fastapi import FastAPI

from backend.api.auth import TokenAuth
from backend.api.errors import install_error_handlers
from backend.api.routes import (
    calibrations,
    datasets,
    episodes,
    exports,
    jobs,
    lease,
    meta,
    programs,
    rig,
    steps,
    store,
    stream,
)
from backend.api.settings import ApiSettings
from backend.assembly import Studio

ROUTERS = (
    meta.router,
    rig.router,
    lease.router,
    programs.router,
    stream.router,
    episodes.router,
    steps.router,
    calibrations.router,
    datasets.router,
    jobs.router,
    exports.router,
    store.router,
)


def create_app(studio: Studio, settings: ApiSettings | None = None) -> FastAPI:
    """The HTTP API over a started :class:`~backend.assembly.Studio` (OpenAPI at /docs)."""
    settings = settings or ApiSettings()
    app = FastAPI(
        title="STS Studio",
        version="0.1.0",
        description="Rig control, live state, episodes, calibrations, datasets and jobs. "
        "Poses: tool frame (STS membrane) in the robot base frame, m, quaternions wxyz.",
    )
    app.state.studio = studio
    app.state.api_settings = settings
    install_error_handlers(app)
    for router in ROUTERS:
        app.include_router(router)
    if settings.token:
        app.add_middleware(TokenAuth, token=settings.token)
    return app
