"""Request dependencies as ``Annotated`` aliases: the studio's store, rig, data folder,
the calling client's id (header ``X-Client-Id``, a label) and its control-lease token
(header ``X-Lease-Token``, the credential that motion commands need)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from fastapi import Depends, Header, Request

from backend import store as st
from backend.api.errors import BadRequest
from backend.assembly import Studio
from backend.rig.errors import RigNotRunning
from backend.rig.lease import check_client_id
from backend.rig.rig import Rig


def get_studio(request: Request) -> Studio:
    return request.app.state.studio


def get_store(request: Request) -> st.Store:
    store = get_studio(request).store
    if store is None:
        raise st.StoreClosed("the studio's store is not open")
    return store


def get_rig(request: Request) -> Rig:
    rig = get_studio(request).rig
    if rig is None or not rig.running:
        raise RigNotRunning("the rig is not running")
    return rig


def get_data_dir(request: Request) -> Path:
    return get_studio(request).data_dir


def get_client_id(
    x_client_id: Annotated[
        str,
        Header(
            min_length=1,
            max_length=64,
            description="who is calling (e.g. 'ui-1', 'eval-job-7'): a label for display "
            "and logs; control is proven by X-Lease-Token, never by this id",
        ),
    ],
) -> str:
    try:
        return check_client_id(x_client_id)
    except ValueError as exc:
        raise BadRequest(str(exc)) from None


def get_lease_token(
    x_lease_token: Annotated[
        str | None,
        Header(
            max_length=128,
            description="the token POST /rig/lease returned; every motion command, program "
            "start, renew and release must present it",
        ),
    ] = None,
) -> str | None:
    return x_lease_token


StudioDep = Annotated[Studio, Depends(get_studio)]
StoreDep = Annotated[st.Store, Depends(get_store)]
RigDep = Annotated[Rig, Depends(get_rig)]
DataDirDep = Annotated[Path, Depends(get_data_dir)]
ClientDep = Annotated[str, Depends(get_client_id)]
TokenDep = Annotated[str | None, Depends(get_lease_token)]
