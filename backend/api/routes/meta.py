"""Health and the task registry."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel

from backend.api.deps import StudioDep

router = APIRouter(tags=["meta"])


class HealthOut(BaseModel):
    ok: bool
    rig_running: bool
    robot: str | None
    data_dir: str


class TaskOut(BaseModel):
    name: str
    door: str
    goal: str


@router.get("/health", response_model=HealthOut)
def health(studio: StudioDep) -> Any:
    rig = studio.rig
    return {
        "ok": True,
        "rig_running": bool(rig is not None and rig.running),
        "robot": None if rig is None else rig.kind,
        "data_dir": str(studio.data_dir),
    }


@router.get("/tasks", response_model=list[TaskOut])
def tasks() -> Any:
    from sim.tasks import TASKS

    return [{"name": t.name, "door": t.door, "goal": t.goal} for t in TASKS.values()]
