"""Replaying a taught trajectory's poses on the stiff arm (no force matching).

This is the twin-only core of a replay: start from the demo's stored start joints and
command, every 10 Hz step, the pose the demo measured at that step. The backend's
replay workflow builds force matching, mode labels and recording on top of it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from sim.tasks import MAX_STEPS, EpisodeJudge, Outcome, get_task
from sim.twin import Twin


def replay_poses(
    twin: Twin,
    task: str,
    start_q: np.ndarray,
    poses: Sequence[tuple[np.ndarray, np.ndarray]],
    on_step: Callable[[int, dict], None] | None = None,
) -> tuple[list[dict], Outcome]:
    """Command ``poses`` (tool position (3,) m, quaternion (4,) wxyz, world) one per
    10 Hz step from ``start_q``; return the per-step ground truth and the verdict."""
    spec = get_task(task)
    twin.reset_to_joints(start_q, task=task)
    verdicts = EpisodeJudge(spec)
    outcome = Outcome(False, False, "")
    for i, (pos, quat) in enumerate(poses[:MAX_STEPS]):
        twin.set_desired_pose(pos, quat)
        twin.step_control()
        truth = twin.ground_truth()
        if on_step is not None:
            on_step(i, truth)
        outcome = verdicts.add(truth, final=i == len(poses) - 1 or i == MAX_STEPS - 1)
        if outcome.done:
            break
    return verdicts.history, outcome


def mean_normal_force(history: Sequence[dict], mask: Sequence[bool] | None = None) -> float:
    """Mean pressing force (N, -F_z on the membrane in the tool frame) over steps in
    handle contact (or over ``mask``)."""
    vals = [
        -float(h["wrench"][2])
        for k, h in enumerate(history)
        if (h["handle_contact"] if mask is None else (k < len(mask) and mask[k]))
    ]
    return float(np.mean(vals)) if vals else 0.0
