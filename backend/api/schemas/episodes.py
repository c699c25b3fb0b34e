"""Schemas of episodes, steps and frames."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from backend.api.schemas.common import Label, Reason, RequestBody, Text

Outcome = Literal["success", "failure", "unknown"]


class EpisodeOut(BaseModel):
    """An episode. Poses ``[x, y, z, qw, qx, qy, qz]`` (m, base frame); joints rad."""

    id: int
    kind: str
    task: str
    parent_id: int | None
    start_joints: list[float] | None
    start_tool_pose: list[float] | None
    seed: int | None
    settings: dict[str, Any]
    calibration_id: int | None
    policy_id: int | None
    outcome: str
    failure_reason: str | None
    labels: list[str]
    notes: str
    review: bool
    status: str
    abort_reason: str | None
    deleted_reason: str | None
    created_at: str
    ended_at: str | None
    step_count: int
    deleted_at: str | None = Field(None, description="when it was soft-deleted")
    purged_at: str | None = Field(
        None, description="when its steps and frames were purged (it keeps its row)"
    )


class EpisodePage(BaseModel):
    items: list[EpisodeOut]
    total: int = Field(description="episodes matching the filters, all pages")
    limit: int
    offset: int


class EpisodePatch(RequestBody):
    """Labelling; fields left out stay as they are. ``labels`` replaces the list,
    ``add_labels``/``remove_labels`` edit it."""

    outcome: Outcome | None = None
    failure_reason: Reason | None = None
    labels: list[Label] | None = Field(None, max_length=64)
    add_labels: list[Label] = Field(default_factory=list, max_length=64)
    remove_labels: list[Label] = Field(default_factory=list, max_length=64)
    notes: Text | None = None
    review: bool | None = None


class ExportIn(RequestBody):
    name: str | None = Field(
        None, max_length=64, description="folder under <data>/exports (default episode-<id>)"
    )
    overwrite: bool = False


class ExportOut(BaseModel):
    path: str = Field(description="the export folder, relative to the data folder")


class StepOut(BaseModel):
    """One step: t s since the episode began; wrench F~ (4,); action (6,) or (7,)."""

    episode_id: int
    index: int
    t: float
    measured_pose: list[float]
    desired_pose: list[float]
    sts_mode: str
    action: list[float] | None
    joints: list[float] | None
    mode_label: str | None
    wrench: list[float] | None
    contact: bool
    ground_truth: dict[str, Any] | None
    frames: list[str] = Field(description="cameras with a stored frame at this step")


class FrameRef(BaseModel):
    index: int
    camera: str
    format: str
    url: str
