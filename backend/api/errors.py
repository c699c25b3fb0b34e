"""Domain errors -> HTTP status codes: one table by exception class, not if/elif.

:data:`STATUS` maps a class to its status; an error is answered with the status of
the nearest class in its MRO that the table names, so a subclass without a row falls
back to its base's (any :class:`~backend.rig.errors.RigError` to 409, any
:class:`~backend.sts.errors.StsError` to 422). Errors no row covers stay 500 (a bug).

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
from backend.rig.errors import (
    LeaseError,
    LeaseHeld,
    LeaseRequired,
    RigError,
    RigNotRunning,
    RigTimeout,
    SafetyError,
)
from backend.sts.errors import StsError
from sim.errors import ActionError, IKError, UnknownTaskError

log = logging.getLogger(__name__)


class BadRequest(ValueError):
    """A request the schemas let through but the route refuses (422)."""


STATUS: dict[type[Exception], int] = {
    st.NotFound: 404,
    st.InvalidValue: 422,
    st.Conflict: 409,
    st.EpisodePurged: 410,
    st.StoreBusy: 503,
    st.StoreFull: 507,  # Insufficient Storage
    st.StoreClosed: 503,
    ActionError: 422,
    UnknownTaskError: 422,
    IKError: 422,
    StsError: 422,
    BadRequest: 422,
    OverflowError: 422,  # a number too large for the database (a last line of defence)
    # the rig (backend.rig.errors): a refusal in the rig's current state is a conflict
    # (RigFaulted, ProgramBusy, RecordingError, RobotError, ...); the rows below differ
    RigError: 409,
    SafetyError: 422,  # the command itself is out of bounds
    LeaseHeld: 423,
    LeaseRequired: 409,
    RigNotRunning: 503,
    RigTimeout: 503,
}


def status_for(exc_class: type[BaseException]) -> int | None:
    """The status of the nearest class in ``exc_class``'s MRO that :data:`STATUS` names
    (None: no row covers it)."""
    for cls in exc_class.__mro__:
        status = STATUS.get(cls)
        if status is not None:
            return status
    return None


async def _domain_error(request: Request, exc: Exception) -> JSONResponse:
    status = status_for(type(exc)) or 500
    body: dict[str, object] = {"detail": str(exc), "error": type(exc).__name__}
    if isinstance(exc, LeaseError):
        body["holder"] = exc.holder
    if status >= 500:
        log.warning("%s %s -> %d: %s", request.method, request.url.path, status, exc)
    return JSONResponse(body, status_code=status)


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
    for exc_class in STATUS:  # one handler; it looks the status up by the MRO
        app.add_exception_handler(exc_class, _domain_error)
    app.add_exception_handler(RequestValidationError, _validation_error)  # type: ignore[arg-type]
