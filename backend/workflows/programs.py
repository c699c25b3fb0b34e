"""The workflows offered over HTTP as rig programs (``POST /rig/programs/{name}``).

``sts-studio serve`` loads :data:`PROGRAMS`; each entry validates its request body with a
pydantic model and runs in the rig thread under the caller's control lease. Results are
JSON-ready dicts (``GET /rig/program``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from backend.assembly import ProgramSpec
from backend.workflows.calibrate import CalibrationRunConfig, calibration_program, store_calibration
from backend.workflows.calibration import Calibration
from backend.workflows.replay import LabelSource, RawDemo, replay_program, switch_step_for
from backend.workflows.teach import scripted_teach_program

TaskName = Literal["FlatHandleOpen", "FlatHandleClose", "GlassKnobOpen", "GlassKnobClose"]


class CalibrateParams(BaseModel):
    seed: int = Field(0, ge=0, le=2**31 - 1, description="seed of the start perturbations")
    accept: bool = Field(False, description="make the fit the active calibration")
    axes: list[Literal["x", "y", "z", "tz"]] = Field(default=["z"], min_length=1)


def calibrate(robot, ctx, seed: int = 0, accept: bool = False, axes: list[str] | None = None):
    run = yield from calibration_program(
        robot, ctx, CalibrationRunConfig(seed=seed, matched_axes=tuple(axes or ["z"]))
    )
    cal_id = store_calibration(ctx.store, run, accept=accept) if ctx.store is not None else None
    return {"calibration_id": cal_id, "active": accept, "fits": run.report()}


class ScriptedDemoParams(BaseModel):
    task: TaskName
    seed: int = Field(0, ge=0, le=2**31 - 1)


def scripted_demo(robot, ctx, task: str, seed: int = 0):
    res = yield from scripted_teach_program(robot, ctx, task, seed)
    return {
        "episode_id": res.episode_id,
        "steps": res.steps,
        "outcome": res.outcome,
        "reason": res.reason,
    }


class ReplayParams(BaseModel):
    raw_episode_id: int = Field(..., ge=1, description="the raw demo to replay")
    force_matching: bool = Field(True, description="use the active calibration")
    labels: Literal["first_contact", "tactile", "visual"] = "first_contact"


def replay(
    robot,
    ctx,
    raw_episode_id: int,
    force_matching: bool = True,
    labels: LabelSource = "first_contact",
):
    from backend import store as st

    raw = RawDemo.from_store(ctx.store, raw_episode_id)
    calibration, cal_id = None, None
    if force_matching:
        active = st.active_calibration(ctx.store)
        if active is None:
            raise ValueError(
                "force matching needs an active calibration; run 'calibrate' with accept first"
            )
        calibration, cal_id = Calibration.from_dict(active.params), active.id
    res = yield from replay_program(
        robot,
        ctx,
        raw,
        calibration=calibration,
        calibration_id=cal_id,
        labels=labels,
        switch_at=switch_step_for(labels, raw) if labels == "first_contact" else None,
    )
    return {
        "episode_id": res.episode_id,
        "outcome": res.outcome,
        "reason": res.reason,
        "switch_step": res.switch_step,
    }


PROGRAMS = {
    "calibrate": ProgramSpec(
        calibrate, CalibrateParams, "run the autonomous calibration and store the fit"
    ),
    "scripted-demo": ProgramSpec(
        scripted_demo, ScriptedDemoParams, "reset a task and let the twin's virtual human teach it"
    ),
    "replay": ProgramSpec(
        replay, ReplayParams, "replay a raw demo (force-matched or not) with mode labels"
    ),
}
