"""The rows the store hands out: frozen dataclasses, JSON columns already parsed.

Poses are ``[x, y, z, qw, qx, qy, qz]`` (m; quaternion wxyz; robot base
frame), joints ``(7,)`` rad, wrench ``F~ = [Fx, Fy, Fz, tau_z]`` (unscaled
marker units), actions ``(6,)`` tool-frame delta (m, rotation vector rad) or
``(7,)`` with the mode output last. Times are ISO 8601 UTC text; step ``t``
is seconds since the episode began.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

T = TypeVar("T")


class Record:
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (images and blobs are left out)."""
        out = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.metadata.get("blob"):
                continue
            out[f.name] = getattr(self, f.name)
        return out


@dataclass(frozen=True)
class Episode(Record):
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
    #: when it was soft-deleted (None: not deleted, or deleted before schema 6)
    deleted_at: str | None = None
    #: when its steps and frames were purged (:func:`backend.store.maintenance.purge_episodes`)
    purged_at: str | None = None


@dataclass(frozen=True)
class Step(Record):
    episode_id: int
    index: int
    t: float
    measured_pose: list[float]
    desired_pose: list[float]
    sts_mode: str
    action: list[float] | None = None
    joints: list[float] | None = None
    mode_label: str | None = None
    wrench: list[float] | None = None
    contact: bool = False
    ground_truth: dict[str, Any] | None = None
    #: where the live STS tracker restarted before this step's frame: (M, 2) px reference
    #: markers, or an empty (0, 2) array when it waited for a reference frame; None when
    #: it went on from the previous step (and for episodes recorded before schema 4)
    sts_reference: np.ndarray | None = field(default=None, metadata={"blob": True})
    images: dict[str, np.ndarray | bytes] = field(default_factory=dict, metadata={"blob": True})


@dataclass(frozen=True)
class Frame(Record):
    """One stored camera frame, still encoded."""

    episode_id: int
    index: int
    camera: str
    format: str
    media_type: str
    height: int
    width: int
    channels: int
    data: bytes = field(repr=False, metadata={"blob": True})


@dataclass(frozen=True)
class Page(Generic[T]):
    """One page of a listing; ``total`` counts every match, not just this page."""

    items: list[T]
    total: int
    limit: int
    offset: int

    def to_dict(self) -> dict[str, Any]:
        items = [i.to_dict() if isinstance(i, Record) else i for i in self.items]
        return {"items": items, "total": self.total, "limit": self.limit, "offset": self.offset}


@dataclass(frozen=True)
class Calibration(Record):
    id: int
    version: int
    created_at: str
    params: dict[str, Any]
    fit_report: dict[str, Any]
    active: bool
    notes: str
    plot_names: list[str]
    plots: dict[str, bytes] = field(default_factory=dict, repr=False, metadata={"blob": True})


@dataclass(frozen=True)
class Dataset(Record):
    id: int
    name: str
    description: str
    episode_ids: list[int]
    query: dict[str, Any] | None
    calibration_id: int | None
    created_at: str


@dataclass(frozen=True)
class Job(Record):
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


@dataclass(frozen=True)
class Model(Record):
    id: int
    job_id: int | None
    dataset: str
    observation_set: str
    profile: str
    seed: int | None
    calibration_id: int | None
    checkpoint_path: str
    metrics: dict[str, Any]
    created_at: str
