"""Schemas of calibrations, datasets and jobs."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from backend.api.schemas.common import Label, RequestBody, RowId, Text


class CalibrationOut(BaseModel):
    id: int
    version: int
    created_at: str
    params: dict[str, Any]
    fit_report: dict[str, Any]
    active: bool
    notes: str
    plot_names: list[str]
    plot_urls: list[str] = Field(default_factory=list)


class DatasetFilterIn(RequestBody):
    """Which complete episodes to take (fields left out match everything)."""

    kind: Literal["raw", "replay", "calibration", "rollout"] | None = None
    task: str | None = Field(None, max_length=128)
    outcome: Literal["success", "failure", "unknown"] | None = None
    label: Label | None = None
    parent_id: RowId | None = None
    review: bool | None = None


class DatasetIn(RequestBody):
    """Exactly one of ``episode_ids`` and ``filter``."""

    name: str = Field(max_length=64, description="unique; letters, digits, _ . -")
    description: Text = ""
    episode_ids: list[RowId] | None = Field(None, max_length=100_000)
    filter: DatasetFilterIn | None = None
    calibration_id: RowId | None = None


class DatasetOut(BaseModel):
    id: int
    name: str
    description: str
    episode_ids: list[int]
    query: dict[str, Any] | None
    calibration_id: int | None
    created_at: str


class JobIn(RequestBody):
    kind: str = Field(max_length=64, description="a job kind the studio offers (GET /jobs/kinds)")
    config: dict[str, Any] = Field(default_factory=dict)


class JobOut(BaseModel):
    id: int
    kind: str
    config: dict[str, Any]
    status: str
    progress: float
    message: str
    pid: int | None
    log_path: str | None
    cancel_requested: bool
    created_at: str
    started_at: str | None
    ended_at: str | None
    result: dict[str, Any] | None


class JobPage(BaseModel):
    items: list[JobOut]
    total: int
    limit: int
    offset: int
