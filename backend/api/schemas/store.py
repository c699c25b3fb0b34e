"""Bodies of ``/store``: the file's usage, purging deleted episodes, VACUUM, backups."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, Field

from backend.api.schemas.common import RequestBody, RowId
from backend.store.maintenance import BACKUP_NAME


class EpisodeUsage(BaseModel):
    kind: str
    status: str
    episodes: int
    purged: int
    steps: int
    frames: int
    frame_bytes: int


class StoreUsageOut(BaseModel):
    path: str
    file_bytes: int
    wal_bytes: int
    reusable_bytes: int = Field(description="free pages inside the file; new recordings reuse them")
    episodes: list[EpisodeUsage]
    purgeable: int = Field(description="deleted episodes that still hold steps and frames")
    purgeable_bytes: int
    purged: int
    data_folder: dict[str, int] = Field(
        default_factory=dict, description="bytes under each top-level entry of the data folder"
    )


class PurgeIn(RequestBody):
    episode_ids: Annotated[list[RowId], Field(max_length=100_000)] | None = Field(
        None, description="these deleted episodes (default: every deleted episode)"
    )
    older_than_days: Annotated[float, Field(ge=0, le=36_500)] | None = Field(
        None, description="only those deleted at least this many days ago"
    )
    confirm: bool = Field(
        False, description="purge for good; false only lists what would be purged"
    )


class PurgeCandidateOut(BaseModel):
    id: int
    kind: str
    task: str
    deleted_reason: str | None
    deleted_at: str | None
    steps: int
    frames: int
    frame_bytes: int
    datasets: list[str]
    children: int = Field(description="episodes recorded from it (replays), not deleted")


class PurgeOut(BaseModel):
    candidates: list[PurgeCandidateOut]
    frame_bytes: int
    purged: list[int] = Field(description="episodes purged (empty unless confirm)")
    reusable_bytes: int | None = None


class VacuumOut(BaseModel):
    file_bytes_before: int
    file_bytes_after: int
    seconds: float


class BackupIn(RequestBody):
    name: Annotated[str, Field(pattern=BACKUP_NAME.pattern)] = Field(
        description="the backup's name: <data>/backups/<name>.db"
    )


class BackupOut(BaseModel):
    path: str = Field(description="inside the data folder")
    file_bytes: int
    episodes: int
    seconds: float
