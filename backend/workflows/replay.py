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
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from backend.workflows.calibration import Calibration
from backend.workflows.force_matching import matched_poses
from backend.workflows.session import Observation, Program, Recorder, SensorSession
from sim.tasks import get_task, judge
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
    observations: list[Observation] = field(default_factory=list)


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
    session: SensorSession,
    recorder: Recorder,
    raw: RawDemo,
    *,
    calibration: Calibration | None = None,
    labels: LabelSource = "first_contact",
    switch_at: int | None = None,
    operator_switch: Callable[[int], bool] | None = None,
) -> Program:
    """Replay ``raw`` (with force matching when ``calibration`` is given); returns a
    :class:`ReplayResult`. ``switch_at`` is the switch step for ``copy``/``first_contact``
    (see :func:`switch_step_for`); ``operator_switch(step)`` is polled for ``operator``."""
    robot = session.robot
    spec = get_task(raw.task)
    poses = (
        matched_poses(calibration, raw.poses, raw.wrench) if calibration is not None else raw.poses
    )
    robot.move_to_joints(raw.start_joints, task=raw.task)
    mode = "tactile" if labels == "tactile" else "visual"
    session.restart(mode)
    start = session.observe()
    recorder.begin(start)
    prev = start.desired
    history: list[dict] = []
    outcome, reason = "unknown", None
    switched: int | None = None
    recorded: list[Observation] = []
    for t, pose in enumerate(poses):
        if mode == "visual" and labels not in ("visual", "tactile"):
            due = (
                operator_switch(t)
                if (labels == "operator" and operator_switch is not None)
                else switch_at == t
            )
            if due:
                session.set_mode("tactile")
                mode, switched = "tactile", t
        robot.set_desired_pose(pose[:3], pose[3:])
        action = tool_delta_between(prev[:3], prev[3:], pose[:3], pose[3:])
        prev = pose
        obs = session.step()
        yield
        recorder.add(obs, action=action, mode_label=mode)
        recorded.append(obs)
        if obs.state.truth is not None:
            history.append({**obs.state.truth, "contact": obs.state.truth["handle_contact"]})
            verdict = judge(spec, history, final=t == len(poses) - 1)
            if verdict.done:
                outcome, reason = (
                    ("success", None) if verdict.success else ("failure", verdict.reason)
                )
                break
    recorder.finish(outcome, reason)
    return ReplayResult(recorder.episode_id, outcome, reason, switched, recorded)


def replay_settings(calibration_id: int | None, matched_axes: Sequence[str], labels: str) -> dict:
    """The settings a replay episode records."""
    return {
        "force_matching": calibration_id is not None,
        "matched_axes": list(matched_axes) if calibration_id is not None else [],
        "mode_policy": {"tactile": "tactile_only", "visual": "visual_only"}.get(labels, "switch"),
        "label_source": labels,
    }
