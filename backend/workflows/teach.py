"""Kinesthetic teaching: freedrive, the STS in tactile mode, recording at 10 Hz.

Recording starts once the tool has moved ``start_threshold`` from where teaching began
(the paper says 0.5 mm; the released system uses 5 mm, our default); the joints at that
moment are the episode's start joints, which replays start from. The rig records each
step: measured and desired pose, F~, the contact flag, both images, mode label
``tactile`` and, on the twin, the ground truth. A raw demo's step has no commanded
action (nobody commands the limp arm); replays derive theirs from the poses.

Who moves the arm: on hardware a person; on the twin a hand target that pulls the wrist
through a spring, set each period by ``hand`` (the UI's dragged handle, an API call, or
the scripted :class:`sim.demonstrator.VirtualHuman` through :class:`ScriptedHand`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backend.rig.operator import with_verdict
from backend.workflows.headless import pose7
from sim.configs import ConfigError
from sim.tasks import MAX_STEPS, EpisodeJudge, get_task


@dataclass(frozen=True)
class TeachSettings:
    start_threshold: float = 0.005  # m moved before recording starts
    max_steps: int = MAX_STEPS
    #: the twin's drawn physics to record with the episode (sim.physics_domain.draw)
    physics: dict[str, Any] | None = field(default=None, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.start_threshold <= 0.05:
            raise ConfigError("start_threshold must be between 0 and 0.05 m")
        if self.max_steps < 1:
            raise ConfigError("max_steps must be at least 1")


@dataclass
class TeachResult:
    episode_id: int | None
    steps: int
    outcome: str  # success / failure / unknown (hardware: the operator decides)
    reason: str | None


def teach_program(
    robot,
    ctx,
    task: str,
    *,
    seed: int | None = None,
    hand: Callable[[object], tuple[np.ndarray, np.ndarray] | None] | None = None,
    stop: Callable[[], bool] | None = None,
    settings: TeachSettings = TeachSettings(),
):
    """Rig program: teach one raw demo of ``task`` from where the arm is now.

    ``hand(snapshot)`` gives the twin's hand target for the coming period (None lets go);
    ``stop()`` ends the demo (the operator's Stop). On the twin the demo ends by itself
    when the task is judged done (and the scripted hand has let go)."""
    spec = get_task(task)
    # the operator's Finish (keep the demo) and verdict, from any client
    ctx.operator.accept("finish", "verdict")
    robot.set_freedrive(True)
    robot.set_sts_mode("tactile")
    ctx.reset_sts_reference()
    yield
    origin = ctx.state
    verdicts = EpisodeJudge(spec)
    steps, waited = 0, 0
    outcome, reason = "unknown", None
    episode_id = None
    try:
        while steps < settings.max_steps and waited < 10 * settings.max_steps:
            if (stop is not None and stop()) or ctx.operator.finish_requested():
                break
            if hand is not None:
                target = hand(ctx.state)
                robot.set_hand_target(*(target if target is not None else (None,)))
            if episode_id is not None:
                ctx.set_step(mode_label="tactile")
            yield
            snap = ctx.state
            if episode_id is None:
                if (
                    float(np.linalg.norm(snap.tool_pos - origin.tool_pos))
                    < settings.start_threshold
                ):
                    waited += 1
                    continue
                episode_id = ctx.begin_episode(
                    kind="raw",
                    task=task,
                    seed=seed,
                    start_joints=snap.q,
                    start_tool_pose=pose7(snap),
                    settings={
                        "start_threshold": settings.start_threshold,
                        "sts_mode": "tactile",
                        **({"physics": settings.physics} if settings.physics else {}),
                    },
                ).id
                continue
            steps += 1
            ctx.report(steps / settings.max_steps, f"teaching: {steps} steps")
            if snap.truth is not None and outcome == "unknown":
                verdict = verdicts.add(snap.truth, final=steps >= settings.max_steps)
                if verdict.done:
                    outcome, reason = (
                        ("success", None) if verdict.success else ("failure", verdict.reason)
                    )
            if outcome == "failure" or (
                outcome == "success" and (spec.goal == "close" or _finished(hand))
            ):
                break
    finally:
        if hand is not None:
            robot.set_hand_target(None)
        robot.set_freedrive(False)
    if episode_id is not None:
        outcome, reason, notes = with_verdict(ctx.operator.verdict, outcome, reason)
        ctx.finish_episode(outcome=outcome, failure_reason=reason, notes=notes)
    return TeachResult(episode_id, steps, outcome, reason)


def _finished(hand) -> bool:
    done = getattr(hand, "finished", None)
    return True if done is None else bool(done())


class ScriptedHand:
    """The twin's virtual human as a ``hand`` for :func:`teach_program`."""

    def __init__(self, twin, task: str, seed: int, config=None) -> None:
        from sim.demonstrator import DemoConfig, VirtualHuman

        self.twin = twin
        self.human = VirtualHuman(config or DemoConfig())
        self.human.start(twin, task, seed)
        self.release_steps = 0

    def __call__(self, _snap) -> tuple[np.ndarray, np.ndarray]:
        if self.human.phase == "release":
            self.release_steps += 1
        return self.human.target(self.twin)

    def finished(self) -> bool:
        """True once the hand has let go and backed off (a few steps of release)."""
        return self.release_steps >= 3


def scripted_teach_program(
    robot, ctx, task: str, seed: int, settings: TeachSettings = TeachSettings()
):
    """Rig program: reset ``task`` at ``seed`` and let the twin's virtual human teach it."""
    robot.reset_task(task, seed)
    yield
    twin = getattr(getattr(robot, "backend", robot), "twin", None)
    if twin is None:
        raise RuntimeError("the scripted demo needs the MuJoCo twin (robot backend 'twin')")
    hand = ScriptedHand(twin, task, seed)
    return (yield from teach_program(robot, ctx, task, seed=seed, hand=hand, settings=settings))
