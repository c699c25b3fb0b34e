"""The control lease: acquire, renew (heartbeat), release, inspect.

Renew at least every ``ttl_s / 2`` s; a lease not renewed for ``ttl_s`` s expires and
the rig stops motion (deadman). Observing (state, stream, episodes) needs no lease.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from backend.api.deps import ClientDep, RigDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.rig import LeaseOut

router = APIRouter(prefix="/rig/lease", tags=["lease"])


@router.get("", response_model=LeaseOut)
def get_lease(rig: RigDep) -> Any:
    return rig.lease.info().to_dict()


@router.post("", response_model=LeaseOut, responses=ERRORS)
def acquire(rig: RigDep, client: ClientDep) -> Any:
    """Take the lease (423 naming the holder if someone else has it)."""
    return rig.lease.acquire(client).to_dict()


@router.post("/renew", response_model=LeaseOut, responses=ERRORS)
def renew(rig: RigDep, client: ClientDep) -> Any:
    """Heartbeat."""
    return rig.lease.renew(client).to_dict()


@router.delete("", response_model=LeaseOut, responses=ERRORS)
def release(rig: RigDep, client: ClientDep) -> Any:
    """Give the lease back; the arm holds its pose."""
    return rig.lease.release(client).to_dict()
