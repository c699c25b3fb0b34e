"""A policy rollout as a rig program: the policy drives the arm through the rig.

:func:`rollout_program` runs in the rig thread like a teach or a replay (the studio's
``Rig``, or a ``HeadlessRig``), so a rollout goes through the same safety checks, STS
processing and recorder: each step stores F~ and the STS contact flag as the rig
measured them, the mode the policy chose (``sts_mode`` and the mode label), the action
applied, and on the twin the ground truth beside them; the Live panel shows it while it
runs, and a cancel (the Stop of the program, a lease change, a fault) holds the arm and
aborts the episode. The policy sees what the rig sees: the snapshot's wrist and STS
images (the frames the store records, so the frames training read) and the tool pose
relative to the start.

A policy action that is not finite or is over the per-step caps is refused, not scaled:
the arm holds, the episode is aborted with the reason, and the program returns the
failure. On the twin the task's automatic check ends the episode (success, slam, slip)
or the step limit does; on hardware the operator's verdict decides (``verdict``).

``POST /rig/programs/rollout`` with ``{"model_id", "task", "seed"}`` starts one
(:data:`PROGRAMS`, loaded by ``sts-studio serve``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from backend.rig.errors import SafetyError
from backend.rig.operator import with_verdict
from backend.workflows.headless import pose7
from backend.workflows.requests import MAX_ID, MAX_SEED, Problems, check_task
from models.observations import PREV_REL_POSES, REL_POSE, STS_RGB, WRIST_RGB
from models.policy import Policy
from models.poses import PoseHistory
from sim.contract import ACTION_DELTA_DIM, MODE_INDEX, mode_of
from sim.tasks import MAX_STEPS, EpisodeJudge, get_task


@dataclass(frozen=True)
class RigRollout:
    """What a rollout program returns."""

    episode_id: int | None
    steps: int
    outcome: str  # success / failure / unknown (hardware without a verdict)
    reason: str | None  # why it failed, or on success the check's words
    aborted: bool = False  # refused action (or cancelled): the episode was aborted
    cancelled: bool = False  # ended by ``should_stop``

    def to_dict(self) -> dict[str, Any]:
        return {
            "episode_id": self.episode_id,
            "steps": self.steps,
            "outcome": self.outcome,
            "reason": self.reason,
            "aborted": self.aborted,
            "cancelled": self.cancelled,
        }


def initial_mode(policy: Policy) -> str:
    """The STS mode a rollout starts in: visual for a policy that switches it, else the
    policy's fixed mode."""
    if policy.spec.has_mode or policy.spec.fixed_mode is None:
        return "visual"
    return mode_of(policy.spec.fixed_mode)


def rollout_settings(policy: Policy, **more: Any) -> dict[str, Any]:
    """The settings a rollout episode records: what the policy sees and outputs."""
    return {
        "observations": list(policy.spec.observations),
        "mode_output": policy.spec.has_mode,
        "profile": policy.metadata.get("profile"),
        **more,
    }


def rollout_program(
    robot,
    ctx,
    policy: Policy,
    task: str,
    seed: int,
    *,
    policy_id: int | None = None,
    max_steps: int | None = None,
    physics: dict | None = None,
    should_stop: Callable[[], bool] | None = None,
):
    """Rig program: reset ``task`` at ``seed`` and let ``policy`` act until the episode
    ends; returns a :class:`RigRollout` (see the module docstring). ``max_steps`` cuts the
    episode short (outcome ``unknown`` unless the check decided first); ``physics``, the
    twin's drawn physics, is recorded in the episode's settings; ``should_stop`` is asked
    every step, and when it says so the episode is aborted ("evaluation cancelled") and the
    result says ``cancelled``. On a rig without a store nothing is
    recorded (quick checks)."""
    spec = get_task(task)
    ctx.operator.accept("verdict")
    mode = initial_mode(policy)
    robot.reset_task(task, seed)
    # an untouched tactile reference first (as a replay takes it), then the start mode
    robot.set_sts_mode("tactile")
    ctx.reset_sts_reference()
    yield
    ctx.hold_sts_reference()
    robot.set_sts_mode(mode)
    yield  # the first frame in the start mode
    history = PoseHistory(pose7(ctx.state))
    more: dict[str, Any] = {"through": "rig"}
    if physics:
        more["physics"] = physics
    recording = ctx.store is not None
    episode_id = None
    if recording:
        episode_id = ctx.begin_episode(
            kind="rollout",
            task=task,
            seed=int(seed),
            policy_id=policy_id,
            settings=rollout_settings(policy, **more),
        ).id
    limit = min(max_steps or MAX_STEPS, MAX_STEPS)
    judge = EpisodeJudge(spec)
    outcome, reason = "unknown", None
    steps = 0
    while steps < limit:
        if should_stop is not None and should_stop():
            if recording:
                ctx.abort_episode("evaluation cancelled")
            return RigRollout(episode_id, steps, "unknown", "evaluation cancelled", True, True)
        snap = ctx.state
        rel, prev = history.observe(pose7(snap))
        action = policy.act(
            {
                WRIST_RGB: snap.images.get("wrist"),
                STS_RGB: snap.images.get("sts"),
                REL_POSE: rel,
                PREV_REL_POSES: prev,
            }
        )
        try:
            if not np.all(np.isfinite(action)):
                raise SafetyError(f"non-finite action {np.round(action, 4).tolist()}")
            # strict: an over-cap step is refused, as an operator's is, not scaled
            applied = robot.apply_action(action[:ACTION_DELTA_DIM], strict=True)
        except SafetyError as exc:
            why = f"policy action refused at step {steps}: {exc}; {judge.contact_story()}"
            if recording:
                ctx.abort_episode(why)
            return RigRollout(episode_id, steps, "failure", why, aborted=True)
        chosen = mode_of(action[MODE_INDEX]) if policy.spec.has_mode else mode
        if policy.spec.has_mode:
            robot.set_sts_mode(chosen)
        ctx.set_step(
            action=np.concatenate([applied, action[MODE_INDEX : MODE_INDEX + 1]]),
            mode_label=chosen,
        )
        yield
        steps += 1
        ctx.report(steps / limit, f"rolling out: step {steps} of at most {limit}")
        truth = ctx.state.truth
        if truth is not None:
            # only the task's own time limit is final: a shorter cut leaves it unknown
            verdict = judge.add(truth, final=steps >= MAX_STEPS)
            if verdict.done:
                outcome = "success" if verdict.success else "failure"
                reason = verdict.reason
                break
    checked = reason
    outcome, reason, notes = with_verdict(
        ctx.operator.verdict, outcome, None if outcome == "success" else reason
    )
    if notes is None and outcome == "success":
        notes = checked  # the check's words ("door fully open")
    if outcome == "unknown" and steps >= limit:
        notes = f"stopped after {steps} steps (the step limit)"
    if recording:
        ctx.finish_episode(outcome=outcome, failure_reason=reason, notes=notes)
    return RigRollout(episode_id, steps, outcome, reason if outcome != "success" else notes)


@dataclass(frozen=True, kw_only=True)
class RolloutRequest:
    """One rollout of a trained model on the rig (the rig program ``rollout``)."""

    model_id: int = field(metadata={"help": "id of a trained model in the store"})
    task: str = field(default="FlatHandleOpen", metadata={"help": "the task to roll out"})
    seed: int = field(default=1000, metadata={"help": "the task's reset seed (the twin's start)"})
    max_steps: int | None = field(
        default=None, metadata={"help": f"cut the episode short (at most {MAX_STEPS})"}
    )

    def __post_init__(self) -> None:
        p = Problems()
        p.whole("model_id", self.model_id, 1, MAX_ID)
        check_task(p, self.task)
        p.whole("seed", self.seed, 0, MAX_SEED)
        p.whole("max_steps", self.max_steps, 1, MAX_STEPS, optional=True)
        p.raise_if_any()


def rollout(robot, ctx, request: RolloutRequest):
    """The HTTP program: load the model from the store, then :func:`rollout_program`."""
    from backend.store import models as store_models

    if ctx.store is None:
        raise RuntimeError("this rig has no store to load models from")
    model = store_models.get_model(ctx.store, model_id=request.model_id)
    policy = Policy.from_checkpoint(Path(model.checkpoint_path))
    res = yield from rollout_program(
        robot, ctx, policy, request.task, request.seed, policy_id=model.id,
        max_steps=request.max_steps,
    )  # fmt: skip
    return res.to_dict()


def check_rollout(store, request: RolloutRequest) -> None:
    """Before a rollout starts over HTTP: the model is in the store (else store.NotFound,
    listing the known ids) and its checkpoint file is there."""
    from backend import store as st
    from backend.store import models as store_models

    model = store_models.get_model(store, model_id=request.model_id)
    if not Path(model.checkpoint_path).is_file():
        raise st.InvalidValue(
            "model_id", f"model {model.id}'s checkpoint {model.checkpoint_path} is missing"
        )


def _programs() -> dict[str, Any]:
    from backend.assembly import ProgramSpec

    return {
        "rollout": ProgramSpec(
            rollout,
            RolloutRequest,
            "roll a trained model out on the rig, recorded as a rollout",
            check=check_rollout,
        )
    }


PROGRAMS = _programs()
