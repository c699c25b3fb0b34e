"""Episodes: list (filters, paging, failed first), get, label, soft delete, restore, export."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query

from backend import store as st
from backend.api.deps import DataDirDep, StoreDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.episodes import EpisodeOut, EpisodePage, EpisodePatch, ExportIn, ExportOut

router = APIRouter(prefix="/episodes", tags=["episodes"])
EpisodeId = Annotated[int, Path(ge=1, le=2**62)]


@router.get("", response_model=EpisodePage, responses=ERRORS)
def list_episodes(
    store: StoreDep,
    kind: Literal["raw", "replay", "calibration", "rollout"] | None = None,
    task: Annotated[str | None, Query(max_length=128)] = None,
    outcome: Literal["success", "failure", "unknown"] | None = None,
    status: Literal["recording", "complete", "aborted", "deleted"] | None = None,
    label: Annotated[str | None, Query(max_length=64)] = None,
    review: bool | None = None,
    parent_id: Annotated[int | None, Query(ge=1, le=2**62)] = None,
    include_deleted: bool = False,
    order: Literal["newest", "oldest", "failed_first"] = "newest",
    limit: Annotated[int, Query(ge=1, le=1000)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
) -> Any:
    """One page of episodes; deleted ones only with ``include_deleted`` or ``status=deleted``."""
    page = st.list_episodes(
        store,
        filter=st.EpisodeFilter(
            kind=kind,
            task=task,
            outcome=outcome,
            status=status,
            label=label,
            review=review,
            parent_id=parent_id,
            include_deleted=include_deleted,
        ),
        order=order,
        limit=limit,
        offset=offset,
    )
    return {
        "items": [e.to_dict() for e in page.items],
        "total": page.total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get("/{episode_id}", response_model=EpisodeOut, responses=ERRORS)
def get_episode(store: StoreDep, episode_id: EpisodeId) -> Any:
    return st.get_episode(store, episode_id=episode_id).to_dict()


@router.patch("/{episode_id}", response_model=EpisodeOut, responses=ERRORS)
def annotate(store: StoreDep, episode_id: EpisodeId, body: EpisodePatch) -> Any:
    """Label: outcome, failure reason, labels, notes, the review flag."""
    kwargs = body.model_dump(exclude_unset=True)
    return st.annotate_episode(store, episode_id=episode_id, **kwargs).to_dict()


@router.delete("/{episode_id}", response_model=EpisodeOut, responses=ERRORS)
def delete(
    store: StoreDep,
    episode_id: EpisodeId,
    reason: Annotated[str, Query(min_length=1, max_length=500, description="why")],
) -> Any:
    """Soft delete: hidden from listings and datasets, kept in the file; restorable."""
    return st.delete_episode(store, episode_id=episode_id, reason=reason).to_dict()


@router.post("/{episode_id}/restore", response_model=EpisodeOut, responses=ERRORS)
def restore(store: StoreDep, episode_id: EpisodeId) -> Any:
    return st.restore_episode(store, episode_id=episode_id).to_dict()


@router.post("/{episode_id}/export", response_model=ExportOut, status_code=201, responses=ERRORS)
def export(store: StoreDep, data_dir: DataDirDep, episode_id: EpisodeId, body: ExportIn) -> Any:
    """Write the episode's signals (CSV) and frames to ``<data>/exports/<name>``."""
    path = st.export_episode(
        store, episode_id=episode_id, data_dir=data_dir, name=body.name, overwrite=body.overwrite
    )
    return {"path": str(path.relative_to(data_dir))}
