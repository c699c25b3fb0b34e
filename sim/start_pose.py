"""Where an episode starts: the joint seed and the search for a good start posture.

The task's start pose (tool frame, world) comes from :mod:`sim.tasks`; turning it into
joint angles is an IK problem with many solutions, some of which run the wrist into a
joint limit on the way to the task's goal. :func:`nominal_joints` picks, among a few
deterministic IK restarts, the one with the widest margin to the limits along the way.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.cabinet import DoorModel
from sim.errors import IKError
from sim.ik import solve_ik
from sim.tasks import OPEN_ANGLE, TaskSpec, tool_quat_for_press

#: Joint configuration the IK starts from (7,) rad: elbow up, wrist turned so the finger
#: points sideways at the doors.
Q_SEED = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])


def nominal_joints(
    model: mujoco.MjModel, doors: DoorModel, spec: TaskSpec, pos: np.ndarray, quat: np.ndarray
) -> np.ndarray:
    """IK (7,) rad of the task's nominal start pose ``pos`` (3,) m, ``quat`` (4,) wxyz:
    of a few deterministic restarts, the solution that keeps the widest margin to the
    joint limits both at the start and where the task ends (the handle at the door's goal
    angle), so the motion between them does not run the wrist into a limit. Raises
    :class:`sim.errors.IKError` when no restart reaches the pose."""
    lo, hi = model.jnt_range[:7, 0], model.jnt_range[:7, 1]
    goal = OPEN_ANGLE + 0.1 if spec.goal == "open" else 0.0
    path = [doors.contact_point(spec.door, a) for a in np.linspace(spec.door_start, goal, 5)[1:]]
    rng = np.random.default_rng(0)
    best, best_margin = None, -np.inf
    for k in range(12):
        seed_q = Q_SEED if k == 0 else Q_SEED + rng.uniform(-1.0, 1.0, 7)
        try:
            q = solve_ik(model, pos, quat, seed_q)
        except IKError:
            continue
        margin = float(np.min(np.minimum(q - lo, hi - q)))
        q_path = q
        for point, press in path:  # follow the handle to the goal angle
            try:
                q_path = solve_ik(model, point, tool_quat_for_press(press), q_path, iters=400)
            except IKError:
                margin -= 1.0  # unreachable on the way: a poor start posture
                break
            margin = min(margin, float(np.min(np.minimum(q_path - lo, hi - q_path))))
        if margin > best_margin:
            best, best_margin = q, margin
    if best is None:
        raise IKError(f"nominal start pose of {spec.name} is not reachable")
    return best
