"""The store file: its usage, purging deleted episodes for good, VACUUM, backups."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from fastapi import APIRouter

from backend import store as st
from backend.api.deps import DataDirDep, StoreDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.store import (
    BackupIn,
    BackupOut,
    PurgeIn,
    PurgeOut,
    StoreUsageOut,
    VacuumOut,
)
from backend.datadir import folder_usage

router = APIRouter(prefix="/store", tags=["store"])


@router.get("", response_model=StoreUsageOut)
def usage(store: StoreDep, data_dir: DataDirDep) -> Any:
    """Size on disk, free pages, and episodes, steps and frame bytes per kind and status;
    what else the data folder holds (job logs, checkpoints, exports)."""
    return {**asdict(st.store_usage(store)), "data_folder": folder_usage(data_dir)}


@router.post("/purge", response_model=PurgeOut, responses=ERRORS)
def purge(store: StoreDep, body: PurgeIn) -> Any:
    """Remove the steps and frames of deleted episodes for good (their rows stay, marked
    purged; they cannot be restored). Without ``confirm`` it only lists them."""
    todo = st.purge_candidates(
        store, episode_ids=body.episode_ids, older_than_days=body.older_than_days
    )
    out: dict[str, Any] = {
        "candidates": [asdict(c) for c in todo],
        "frame_bytes": sum(c.frame_bytes for c in todo),
        "purged": [],
    }
    if body.confirm and todo:
        done = st.purge_episodes(store, episode_ids=[c.id for c in todo])
        out.update(purged=done.purged, reusable_bytes=done.reusable_bytes)
    return out


@router.post("/vacuum", response_model=VacuumOut, responses=ERRORS)
def vacuum(store: StoreDep) -> Any:
    """Rewrite the file without its free pages (409 while an episode is recording)."""
    return asdict(st.vacuum(store))


@router.post("/backup", response_model=BackupOut, status_code=201, responses=ERRORS)
def backup(store: StoreDep, data_dir: DataDirDep, body: BackupIn) -> Any:
    """A consistent copy of the store at ``<data>/backups/<name>.db`` (never overwritten),
    taken while the studio runs."""
    result = asdict(st.backup_to_data_folder(store, data_dir, body.name))
    result["path"] = str(Path(result["path"]).relative_to(data_dir.resolve()))
    return result
