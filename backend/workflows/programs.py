"""The workflows offered over HTTP as rig programs (``POST /rig/programs/{name}``).

``sts-studio serve`` loads :data:`PROGRAMS`; each entry names the workflow's request
dataclass (:mod:`backend.workflows.requests`), from which the route derives the strict
JSON body (:func:`backend.api.schemas.requests.request_model`), and a program taking the
validated request; it runs in the rig thread under the caller's control lease. Results
are JSON-ready dicts (``GET /rig/program``).
"""

from __future__ import annotations

from backend.assembly import ProgramSpec
from backend.workflows.requests import (
    CalibrateRequest,
    ReplayEpisodeRequest,
    ScriptedDemoRequest,
    TeachRequest,
)
from backend.workflows.service import (
    calibrate_program,
    matching_calibration,
    replay_args,
    scripted_demo_program,
)


def calibrate(robot, ctx, request: CalibrateRequest):
    run, cal_id = yield from calibrate_program(robot, ctx, request)
    return {"calibration_id": cal_id, "active": request.accept, "fits": run.report()}


def scripted_demo(robot, ctx, request: ScriptedDemoRequest):
    res = yield from scripted_demo_program(robot, ctx, request)
    return {
        "episode_id": res.episode_id,
        "steps": res.steps,
        "outcome": res.outcome,
        "reason": res.reason,
    }


def replay(robot, ctx, request: ReplayEpisodeRequest):
    from backend.workflows.replay import RawDemo, replay_program

    raw = RawDemo.from_store(ctx.store, request.raw_episode_id)
    calibration, cal_id = matching_calibration(ctx.store, request.force_matching)
    kwargs = replay_args(ctx.store, raw, request.labels, calibration, cal_id)
    res = yield from replay_program(
        robot, ctx, raw, speed=request.speed, count_in_s=float(request.count_in_s), **kwargs
    )
    switch = ctx.operator.switch
    return {
        "episode_id": res.episode_id,
        "outcome": res.outcome,
        "reason": res.reason,
        "switch_step": res.switch_step,
        "press_latency_ms": None if switch is None else switch.latency_ms,
    }


def teach(robot, ctx, request: TeachRequest):
    """A raw demo taught by the lease holder from any client: freedrive on hardware; on
    the twin the hand target (``POST /rig/hand-target``) pulls the wrist. Ends when the
    twin judges the task done, at ``POST /rig/program/finish`` (kept, with the operator's
    verdict if given) or at the step limit; a cancel aborts it."""
    from backend.workflows.teach import TeachSettings, teach_program

    settings = TeachSettings(max_steps=request.max_steps)
    try:
        res = yield from teach_program(
            robot, ctx, request.task, seed=request.seed, settings=settings
        )
    finally:
        if ctx.robot_kind == "twin":
            robot.set_hand_target(None)
    return {
        "episode_id": res.episode_id,
        "steps": res.steps,
        "outcome": res.outcome,
        "reason": res.reason,
    }


PROGRAMS = {
    "calibrate": ProgramSpec(
        calibrate, CalibrateRequest, "run the autonomous calibration and store the fit"
    ),
    "scripted-demo": ProgramSpec(
        scripted_demo,
        ScriptedDemoRequest,
        "reset a task and let the twin's virtual human teach it",
    ),
    "replay": ProgramSpec(
        replay,
        ReplayEpisodeRequest,
        "replay a raw demo (force-matched or not) with mode labels, perhaps the operator's",
    ),
    "teach": ProgramSpec(
        teach, TeachRequest, "teach a raw demo: freedrive, or the twin's hand target over HTTP"
    ),
}
