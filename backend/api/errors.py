"""Domain errors -> HTTP status codes, by exception class (a registry, not if/elif).

Bodies are ``{"detail": "<message>", "error": "<ClassName>"}`` (plus ``holder`` for
lease refusals); the message says what was wrong and what would be valid. Request
validation errors keep FastAPI's 422 body (a list of what failed where).
"""

from __future__ import annotations

import logging
import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from backend import store as st
from backend.rig.core import ProgramBusy, RigFaulted
from backend.rig.lease import LeaseError, LeaseHeld, LeaseRequired
from backend.rig.recorder import RecordingError
from backend.rig.rig import RigNotRunning, RigTimeout
from backend.rig.robot import NotSupportedError, RobotError
from backend.rig.safety import SafetyError
from backend.sts.errors import StsError
from sim.errors import ActionError, IKError, UnknownTaskError

log = logging.getLogger(__name__)


class BadRequest(ValueError):
    """A request the schemas let through but the route refuses (422)."""


STATUS: dict[type[Exception], int] = {
    st.NotFound: 404,
    st.InvalidValue: 422,
    st.Conflict: 409,
    st.StoreBusy: 503,
    st.StoreClosed: 503,
    ActionError: 422,
    UnknownTaskError: 422,
    IKError: 422,
    SafetyError: 422,
    StsError: 422,
    BadRequest: 422,
    OverflowError: 422,  # a number too large for the database (a last line of defence)
    LeaseHeld: 423,
    LeaseRequired: 409,
    RigFaulted: 409,
    ProgramBusy: 409,
    RecordingError: 409,
    NotSupportedError: 409,
    RobotError: 409,
    RigNotRunning: 503,
    RigTimeout: 503,
}


def _handler(status: int):
    async def handle(request: Request, exc: Exception) -> JSONResponse:
        body: dict[str, object] = {"detail": str(exc), "error": type(exc).__name__}
        if isinstance(exc, LeaseError):
            body["holder"] = exc.holder
        if status >= 500:
            log.warning("%s %s -> %d: %s", request.method, request.url.path, status, exc)
        return JSONResponse(body, status_code=status)

    return handle


def _plain(value: Any) -> Any:
    """JSON-safe copy of a validation error's details (echoed inputs may hold inf, NaN or
    bytes that are not UTF-8; they must not turn a 422 into a 500)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, bytes | bytearray):
        return bytes(value[:200]).decode("utf-8", "replace")
    if value is None or isinstance(value, str | int | float | bool):
        return value
    return str(value)


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    return JSONResponse({"detail": _plain(exc.errors())}, status_code=422)


def install_error_handlers(app: FastAPI) -> None:
    for exc_class, status in STATUS.items():
        app.add_exception_handler(exc_class, _handler(status))
    app.add_exception_handler(RequestValidationError, _validation_error)  # type: ignore[arg-type]
