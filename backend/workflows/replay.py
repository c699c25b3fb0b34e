"""Replays of raw demos on the stiff arm, with mode-switch labels (DESIGN.md sections 1, 6).

A replay starts exactly at the raw demo's stored start joints and commands, each step,
the raw demo's measured pose, shifted by force matching when a calibration is given
(:func:`backend.workflows.force_matching.matched_poses`). The commanded tool-frame deltas
are the training actions. The STS starts in visual mode; the mode switch to tactile is
recorded as the label of the step it happened at. Where it comes from:

- ``operator``: a callable polled every step (the UI button or an API call) that says
  "switch now";
- ``copy``: the step at which an earlier replay of the same raw demo switched;
- ``first_contact``: the first step at which the raw demo's contact flag was on;
- variants ``tactile`` / ``visual``: the sensor stays in that mode throughout.

For a person pressing Mode switch on the twin, ``speed`` slows the replay (0.25x to
1x of the rig's speed; the real robot always runs in real time) and ``count_in_s``
holds the arm at the start for a few seconds (wall time) first, counting down in the
program's message, so the operator is ready before the first step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from backend.rig.operator import with_verdict
from backend.workflows.calibration_fit import Calibration
from backend.workflows.force_matching import matched_poses
from backend.workflows.headless import pose7, wrench4
from backend.workflows.requests import MAX_COUNT_IN_S, SPEED_RANGE
from sim.tasks import EpisodeJudge, get_task
from sim.transforms import tool_delta_between

LabelSource = Literal["operator", "copy", "first_contact", "tactile", "visual"]
LABEL_SOURCES: tuple[str, ...] = ("operator", "copy", "first_contact", "tactile", "visual")


@dataclass
class RawDemo:
    """What a replay needs of a raw demo: start joints, per-step measured poses (T, 7),
    F~ (T, 4) and contact flags (T,)."""

    episode_id: int | None
    task: str
    start_joints: np.ndarray
    poses: np.ndarray
    wrench: np.ndarray
    contact: np.ndarray
    seed: int | None = None

    @classmethod
    def from_store(cls, store, episode_id: int) -> RawDemo:
        from backend import store as st

        ep = st.get_episode(store, episode_id=episode_id)
        if ep.kind != "raw":
            raise ValueError(
                f"episode {episode_id} is a {ep.kind} episode; replays need a raw demo"
            )
        steps = st.get_steps(store, episode_id=episode_id)
        if not steps:
            raise ValueError(f"raw demo {episode_id} has no steps")
        return cls(
            episode_id,
            ep.task,
            np.asarray(ep.start_joints if ep.start_joints is not None else steps[0].joints, float),
            np.array([s.measured_pose for s in steps], float),
            np.array([s.wrench if s.wrench is not None else [0, 0, 0, 0] for s in steps], float),
            np.array([bool(s.contact) for s in steps]),
            ep.seed,
        )


@dataclass
class ReplayResult:
    episode_id: int | None
    outcome: str
    reason: str | None
    switch_step: int | None
    wrench: np.ndarray  # (T, 4) F~ per replayed step (zeros in visual mode)


def switch_step_for(source: LabelSource, raw: RawDemo, copied: int | None = None) -> int | None:
    """The step index at which the sensor switches to tactile for a headless source."""
    if source == "first_contact":
        hits = np.flatnonzero(raw.contact)
        return int(hits[0]) if hits.size else None
    if source == "copy":
        if copied is None:
            raise ValueError(
                "label source 'copy' needs an earlier replay of the same raw demo with a switch"
            )
        return copied
    return None


def replay_program(
    robot,
    ctx,
    raw: RawDemo,
    *,
    calibration: Calibration | None = None,
    calibration_id: int | None = None,
    labels: LabelSource = "first_contact",
    switch_at: int | None = None,
    operator_switch: Callable[[int], bool] | None = None,
    speed: float = 1.0,
    count_in_s: float = 0.0,
):
    """Rig program: replay ``raw`` (force-matched when ``calibration`` is given) and
    record it as a replay of it; returns a :class:`ReplayResult`.

    ``switch_at`` is the switch step for ``copy``/``first_contact`` (see
    :func:`switch_step_for`). With ``operator`` labels the switch lands on the first
    step that begins after the operator's ``mode_switch`` command arrived (any client:
    :mod:`backend.rig.operator`); ``operator_switch(step)``, if given, is polled instead.
    The operator's ``verdict`` is taken too (the outcome on hardware, a recorded override
    of the automatic check on the twin)."""
    if labels not in LABEL_SOURCES:
        raise ValueError(f"unknown label source {labels!r}; valid: {', '.join(LABEL_SOURCES)}")
    check_speed(speed, count_in_s)
    if speed != 1.0 and ctx.robot_kind != "twin":
        raise ValueError(f"the {ctx.robot_kind} robot replays in real time; give speed 1")
    ctx.operator.accept("verdict")
    if labels == "operator":
        ctx.operator.accept("mode_switch")
        if operator_switch is None:
            operator_switch = lambda t: ctx.operator.take_switch(t) is not None  # noqa: E731
    poses = (
        matched_poses(calibration, raw.poses, raw.wrench) if calibration is not None else raw.poses
    )
    robot.move_to_joints(raw.start_joints, task=raw.task)
    at_start = robot.state()
    # a no-contact tactile reference first: the switch back to tactile happens at contact
    robot.set_sts_mode("tactile")
    ctx.reset_sts_reference()
    yield
    ctx.hold_sts_reference()
    mode = "tactile" if labels == "tactile" else "visual"
    robot.set_sts_mode(mode)
    if speed != 1.0:
        ctx.set_pace(speed)
    # count-in: wall seconds at this pace, shown as a countdown (nothing is recorded yet)
    periods = round(count_in_s * speed / ctx.period_s)
    for k in range(periods, 0, -1):
        left = k * ctx.period_s / speed
        ctx.report(0.0, f"starting in {left:.0f} s (count-in)" if left >= 1 else "go")
        yield
    start = ctx.state
    ep = ctx.begin_episode(
        kind="replay",
        task=raw.task,
        parent_id=raw.episode_id,
        seed=raw.seed,
        start_joints=at_start.q,
        start_tool_pose=np.concatenate([at_start.tool_pos, at_start.tool_quat]),
        calibration_id=calibration_id,
        settings=replay_settings(
            calibration_id if calibration is not None else None,
            calibration.matched_axes if calibration is not None else (),
            labels,
        ),
    )
    prev = pose7(start)
    verdicts = EpisodeJudge(get_task(raw.task))
    wrench: list[np.ndarray] = []
    outcome, reason = "unknown", None
    switched: int | None = None
    try:
        for t, pose in enumerate(poses):
            if mode == "visual" and labels not in ("visual", "tactile"):
                due = (
                    operator_switch(t)
                    if (labels == "operator" and operator_switch is not None)
                    else switch_at == t
                )
                if due:
                    robot.set_sts_mode("tactile")
                    mode, switched = "tactile", t
            robot.set_desired_pose(pose[:3], pose[3:])
            ctx.set_step(
                action=tool_delta_between(prev[:3], prev[3:], pose[:3], pose[3:]), mode_label=mode
            )
            prev = pose
            yield
            snap = ctx.state
            wrench.append(wrench4(snap))
            ctx.report((t + 1) / len(poses), f"replaying step {t + 1} of {len(poses)}")
            if snap.truth is not None:
                verdict = verdicts.add(snap.truth, final=t == len(poses) - 1)
                if verdict.done:
                    outcome, reason = (
                        ("success", None) if verdict.success else ("failure", verdict.reason)
                    )
                    break
    finally:
        ctx.release_sts_reference()
    outcome, reason, notes = with_verdict(ctx.operator.verdict, outcome, reason)
    ctx.finish_episode(outcome=outcome, failure_reason=reason, notes=notes)
    return ReplayResult(ep.id, outcome, reason, switched, np.array(wrench).reshape(-1, 4))


def check_speed(speed: float, count_in_s: float) -> None:
    """ValueError naming the valid ranges for a replay's speed and count-in."""
    lo, hi = SPEED_RANGE
    if isinstance(speed, bool) or not isinstance(speed, int | float) or not lo <= speed <= hi:
        raise ValueError(f"replay speed {speed!r} is not valid; give {lo} to {hi} (x real time)")
    if (
        isinstance(count_in_s, bool)
        or not isinstance(count_in_s, int | float)
        or not 0 <= count_in_s <= MAX_COUNT_IN_S
    ):
        raise ValueError(f"count-in {count_in_s!r} s is not valid; give 0 to {MAX_COUNT_IN_S} s")


def replay_settings(calibration_id: int | None, matched_axes: Sequence[str], labels: str) -> dict:
    """The settings a replay episode records."""
    return {
        "force_matching": calibration_id is not None,
        "matched_axes": list(matched_axes) if calibration_id is not None else [],
        "mode_policy": {"tactile": "tactile_only", "visual": "visual_only"}.get(labels, "switch"),
        "label_source": labels,
    }
