"""Rig programs offered by the studio (teach, replay, calibrate, ...), started over HTTP.

The studio's ``programs`` registry (:class:`backend.assembly.ProgramSpec` by name) decides
what is offered; ``POST /rig/programs/{name}`` validates the body with the program's
parameters and starts it under the caller's lease. The parameters are a workflow's
request dataclass (the body is derived from it by
:func:`backend.api.schemas.requests.request_model`; the program gets ``request=``) or a
pydantic model (the program gets its fields as keyword arguments). Progress and the result are at
``GET /rig/program`` and in the stream; ``POST /rig/program/cancel`` stops it.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, HTTPException, Path
from pydantic import BaseModel, ValidationError

from backend import store as st
from backend.api.deps import ClientDep, RigDep, StudioDep, TokenDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.requests import request_model
from backend.api.schemas.rig import ProgramOut

router = APIRouter(prefix="/rig/programs", tags=["programs"])


def _body_model(params: Any) -> type[BaseModel]:
    """The pydantic model validating a program's body: its own, or one derived from a
    request dataclass."""
    return params if issubclass(params, BaseModel) else request_model(params)


class ProgramInfo(BaseModel):
    name: str
    help: str
    params: dict[str, Any] | None


@router.get("", response_model=list[ProgramInfo])
def list_programs(studio: StudioDep) -> Any:
    """The programs this studio offers, with the JSON schema of their parameters."""
    out = []
    for name, spec in sorted(studio.programs.items()):
        schema = _body_model(spec.params).model_json_schema() if spec.params is not None else None
        out.append({"name": name, "help": spec.help, "params": schema})
    return out


@router.post("/{name}", response_model=ProgramOut, status_code=202, responses=ERRORS)
def start_program(
    studio: StudioDep,
    rig: RigDep,
    client: ClientDep,
    token: TokenDep,
    name: Annotated[str, Path(max_length=64)],
    params: Annotated[dict[str, Any], Body(default_factory=dict)],
) -> Any:
    """Start program ``name`` with ``params`` (a JSON object) under the caller's lease."""
    spec = studio.programs.get(name)
    if spec is None:
        valid = ", ".join(sorted(studio.programs)) or "none yet"
        raise HTTPException(404, f"no program {name!r}; valid programs: {valid}")
    if spec.params is None:
        if params:
            raise HTTPException(422, f"program {name!r} takes no parameters")
        kwargs: dict[str, Any] = {}
    else:
        try:
            body = _body_model(spec.params).model_validate(params)
        except ValidationError as exc:
            raise HTTPException(422, f"program {name!r} parameters: {exc}") from None
        kwargs = {"request": body.to_request()} if hasattr(body, "to_request") else dict(body)
        if spec.check is not None and studio.store is not None:
            try:
                spec.check(studio.store, kwargs.get("request", body))
            except st.NotFound as exc:
                raise HTTPException(404, f"program {name!r}: {exc}") from None
            except st.InvalidValue as exc:
                raise HTTPException(422, f"program {name!r}: {exc}") from None
    handle = rig.run_program(spec.fn, token=token, caller=client, name=name, **kwargs)
    return handle.to_dict()
