"""Schemas of the rig's routes: commands, lease, recording, programs, state."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field

from backend.api.schemas.common import (
    Delta6,
    Joints7,
    Label,
    Quat,
    Reason,
    RequestBody,
    RowId,
    Seed,
    Text,
    Vec3,
)
from sim.contract import StsMode

EpisodeKind = Literal["raw", "replay", "calibration", "rollout"]
Outcome = Literal["success", "failure", "unknown"]


class ResetIn(RequestBody):
    task: str = Field(description="a task name (GET /tasks)", max_length=128)
    seed: Seed = 0


class JointsIn(RequestBody):
    q: Joints7
    task: str | None = Field(None, max_length=128)


class FreedriveIn(RequestBody):
    on: bool


class ActionIn(RequestBody):
    delta: Delta6


class PoseIn(RequestBody):
    pos: Vec3
    quat: Quat


class HandTargetIn(RequestBody):
    pos: Vec3 | None = Field(description="where the simulated hand pulls the tool; null lets go")
    quat: Quat | None = None


class StsModeIn(RequestBody):
    mode: StsMode


Verdict = Literal["success", "failure"]


class VerdictIn(RequestBody):
    outcome: Verdict = Field(description="the operator's verdict on the running program's episode")
    reason: str | None = Field(None, max_length=500, description="why it failed")


class FinishIn(RequestBody):
    outcome: Verdict | None = Field(
        None, description="the operator's verdict with it (hardware has no automatic check)"
    )
    reason: str | None = Field(None, max_length=500)


class RecordingStartIn(RequestBody):
    kind: EpisodeKind
    task: str | None = Field(None, max_length=128, description="default: the last reset's task")
    seed: Seed | None = None
    settings: dict[str, Any] = Field(default_factory=dict)
    parent_id: RowId | None = None
    calibration_id: RowId | None = None
    policy_id: RowId | None = None
    labels: list[Label] = Field(default_factory=list, max_length=64)
    notes: Text = ""


class RecordingStopIn(RequestBody):
    outcome: Outcome = "unknown"
    failure_reason: Reason | None = None
    labels: list[Label] | None = Field(None, max_length=64)
    notes: Text | None = None


class AbortIn(RequestBody):
    reason: Reason


class CommandOut(BaseModel):
    """What a command did; motion commands also return the desired pose after it."""

    desired_pos: list[float] | None = None
    desired_quat: list[float] | None = None
    applied: list[float] | None = Field(None, description="the action delta applied (6,)")
    detail: dict[str, Any] = Field(default_factory=dict)


class LeaseOut(BaseModel):
    holder: str | None
    expires_in_s: float | None
    ttl_s: float
    epoch: int


class LeaseGrantOut(LeaseOut):
    token: str = Field(
        description="the secret that proves control: send it as X-Lease-Token with every "
        "motion command, program start, renew and release; never shown to other clients"
    )


class ProgramOut(BaseModel):
    id: int
    name: str
    client_id: str
    status: str
    progress: float
    message: str
    error: str | None
    cancel_reason: str | None
    result: Any = Field(None, description="what the program returned (JSON), once it succeeded")
    operator: dict[str, Any] | None = Field(
        None,
        description="the operator inputs it takes (accepts), the Mode switch press that "
        "landed (switch: who, when, step, latency_ms) and the verdict given",
    )


class ImageOut(BaseModel):
    format: str
    media_type: str
    data: str = Field(description="base64 of the encoded image")


class StateOut(BaseModel):
    """One rig snapshot. Poses: tool frame (STS membrane) in the base frame, m, wxyz."""

    seq: int
    wall_time: float
    t: float = Field(description="robot clock, s")
    kind: str
    q: list[float]
    tool_pos: list[float]
    tool_quat: list[float]
    desired_pos: list[float]
    desired_quat: list[float]
    freedrive: bool
    sts_mode: str
    wrench: list[float] | None = Field(description="F~ (Fx, Fy, Fz, tau_z), tactile mode")
    external_wrench: list[float] | None = Field(
        None,
        description="the robot's estimated external wrench at the tool, tool frame "
        "(Fx, Fy, Fz N, Tx, Ty, Tz Nm); hardware that gives one (a Panda), else null",
    )
    contact: bool
    sts_reference: bool
    truth: dict[str, Any] | None
    task: str | None
    seed: int | None
    resets: int = Field(0, description="scene resets so far (by the operator or a program)")
    fault: dict[str, Any] | None
    lease: LeaseOut
    recording: dict[str, Any] | None
    program: ProgramOut | None
    realtime: bool
    tick_ms: float
    cameras: list[str]
    images: dict[str, ImageOut] | None = None
