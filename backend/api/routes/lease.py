"""The control lease: acquire, renew (heartbeat), release, inspect.

Acquiring returns a secret ``token``; renew, release and every motion command must send
it as ``X-Lease-Token``. The client id (``X-Client-Id``) is only a label: sending the
holder's id without its token is refused (423) and logged. Renew at least every ``ttl_s / 2`` s; a lease not renewed for ``ttl_s`` s expires and
the rig stops motion (deadman). Observing (state, stream, episodes) needs no lease.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from backend.api.deps import ClientDep, RigDep, TokenDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.rig import LeaseGrantOut, LeaseOut

router = APIRouter(prefix="/rig/lease", tags=["lease"])


@router.get("", response_model=LeaseOut)
def get_lease(rig: RigDep) -> Any:
    return rig.lease.info().to_dict()


@router.post("", response_model=LeaseGrantOut, responses=ERRORS)
def acquire(rig: RigDep, client: ClientDep, token: TokenDep) -> Any:
    """Take the free lease and get its token (423 naming the holder if it is held; with
    the holder's token this renews and returns the same token)."""
    return rig.lease.acquire(client, token).to_dict()


@router.post("/renew", response_model=LeaseOut, responses=ERRORS)
def renew(rig: RigDep, token: TokenDep) -> Any:
    """Heartbeat (X-Lease-Token)."""
    return rig.lease.renew(token).to_dict()


@router.delete("", response_model=LeaseOut, responses=ERRORS)
def release(rig: RigDep, token: TokenDep) -> Any:
    """Give the lease back (X-Lease-Token); the arm holds its pose."""
    return rig.lease.release(token).to_dict()
