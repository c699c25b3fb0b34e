"""Jobs: list, get, cancel, and create through the studio's job launchers.

The kinds offered are the studio's job launchers, ``Studio(job_launchers={kind: launch})``
(``sts-studio serve`` offers those of :mod:`backend.jobs.launchers`, their configs checked
at submission): ``launch(store, config) -> Job`` creates the job row and starts its
process; ``POST /jobs {kind, config}`` calls it. Kinds not offered get 422 listing those
that are.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query

from backend import store as st
from backend.api.deps import StoreDep, StudioDep
from backend.api.errors import BadRequest
from backend.api.routes.rig import ERRORS
from backend.api.schemas.catalog import JobIn, JobOut, JobPage

router = APIRouter(prefix="/jobs", tags=["jobs"])
JobId = Annotated[int, Path(ge=1, le=2**62)]


@router.get("", response_model=JobPage, responses=ERRORS)
def list_jobs(
    store: StoreDep,
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"] | None = None,
    kind: Annotated[str | None, Query(max_length=64)] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
) -> Any:
    page = st.list_jobs(store, status=status, kind=kind, limit=limit, offset=offset)
    return {
        "items": [j.to_dict() for j in page.items],
        "total": page.total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get("/kinds", response_model=list[str])
def job_kinds(studio: StudioDep) -> Any:
    """The job kinds ``POST /jobs`` can start."""
    return sorted(studio.job_launchers)


@router.post("", response_model=JobOut, status_code=201, responses=ERRORS)
def create_job(studio: StudioDep, store: StoreDep, body: JobIn) -> Any:
    launcher = studio.job_launchers.get(body.kind)
    if launcher is None:
        valid = ", ".join(sorted(studio.job_launchers)) or "none yet"
        raise BadRequest(f"job kind {body.kind!r} is not offered; valid kinds: {valid}")
    return launcher(store, body.config).to_dict()


@router.get("/{job_id}", response_model=JobOut, responses=ERRORS)
def get_job(store: StoreDep, job_id: JobId) -> Any:
    return st.get_job(store, job_id=job_id).to_dict()


@router.post("/{job_id}/cancel", response_model=JobOut, responses=ERRORS)
def cancel_job(store: StoreDep, job_id: JobId) -> Any:
    """A queued job is cancelled at once; a running one is asked to stop."""
    return st.request_cancel(store, job_id=job_id).to_dict()
