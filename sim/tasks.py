"""The four door tasks: nominal start poses, seeded start randomisation and success.

Each task is a row in :data:`TASKS`, keyed by name. A start pose is the tool pose
(``tool`` site: membrane centre, +z out of the membrane) from which the finger reaches
the handle: backed off from the contact point along the press direction and away from
the door, then randomised uniformly in a 3 cm cube in the tool frame and by
+-0.15 rad about the tool z axis (the released system's convention).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sim.errors import UnknownTaskError
from sim.transforms import mat_to_quat, quat_mul, quat_to_mat, rotvec_to_quat

#: Door angle (rad) counted as fully open.
OPEN_ANGLE = 0.7
#: Door angle (rad) counted as closed.
CLOSED_ANGLE = 0.02
#: Closing speed (rad/s) at which a door hitting its frame has slammed.
SLAM_SPEED = 0.9
#: At most 12 s of 10 Hz steps.
MAX_STEPS = 120


@dataclass(frozen=True)
class TaskSpec:
    """One task. Angles in rad, distances in m."""

    name: str
    door: Literal["flat", "knob"]
    goal: Literal["open", "close"]
    door_start: float
    standoff: float = 0.045  # back from the contact point, against the press direction
    clearance: float = 0.012  # away from the door face, toward the robot
    cube: float = 0.03
    yaw_range: float = 0.15


TASKS: dict[str, TaskSpec] = {
    t.name: t
    for t in (
        TaskSpec("FlatHandleOpen", "flat", "open", 0.0),
        TaskSpec("FlatHandleClose", "flat", "close", 0.6),
        TaskSpec("GlassKnobOpen", "knob", "open", 0.0),
        TaskSpec("GlassKnobClose", "knob", "close", 0.6),
    )
}


def get_task(name: str) -> TaskSpec:
    """The task called ``name``; UnknownTaskError lists the valid names otherwise."""
    try:
        return TASKS[name]
    except KeyError:
        raise UnknownTaskError(f"unknown task {name!r}; valid tasks: {', '.join(TASKS)}") from None


def tool_quat_for_press(press: np.ndarray) -> np.ndarray:
    """Tool orientation pressing along the horizontal unit vector ``press`` (world):
    tool z = press, tool x = world up, tool y = z x x."""
    z = np.asarray(press, float) / np.linalg.norm(press)
    x = np.array([0.0, 0.0, 1.0])
    y = np.cross(z, x)
    return mat_to_quat(np.column_stack([x, y, z]))


def nominal_start(contact: np.ndarray, press: np.ndarray, door_normal: np.ndarray, spec: TaskSpec):
    """Nominal start tool pose (pos, quat) for a handle contact point and press direction."""
    pos = contact - spec.standoff * press + spec.clearance * door_normal
    return pos, tool_quat_for_press(press)


def randomise_start(
    pos: np.ndarray, quat: np.ndarray, spec: TaskSpec, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Seeded start: uniform in a cube (side ``spec.cube``) in the tool frame, and a
    uniform rotation of +-``spec.yaw_range`` about the tool z axis. Same seed, same pose."""
    rng = np.random.default_rng(seed)
    offset = rng.uniform(-spec.cube / 2, spec.cube / 2, size=3)
    yaw = rng.uniform(-spec.yaw_range, spec.yaw_range)
    new_pos = pos + quat_to_mat(quat) @ offset
    new_quat = quat_mul(quat, rotvec_to_quat(np.array([0.0, 0.0, yaw])))
    return new_pos, new_quat


@dataclass
class Outcome:
    """Automatic verdict of an episode in the twin."""

    done: bool
    success: bool
    reason: str


class EpisodeJudge:
    """Keeps one episode's per-step ground truth (``Twin.ground_truth()`` dicts) and
    judges it after every step: ``outcome = judge.add(truth, final)``."""

    def __init__(self, spec: TaskSpec) -> None:
        self.spec = spec
        self.history: list[dict] = []

    def add(self, truth: dict, final: bool) -> Outcome:
        self.history.append({**truth, "contact": truth["handle_contact"]})
        return judge(self.spec, self.history, final)

    def contact_story(self) -> str:
        """Where the finger and the handle stood in the steps so far, in words, for a
        reason that ends an episode early (a refused action): "the finger never touched
        the handle", "the finger had left the handle N steps before" (N steps judged since
        its last contact) or "the finger was on the handle"."""
        touched = [k for k, h in enumerate(self.history) if h["contact"]]
        if not touched:
            return "the finger never touched the handle"
        since = len(self.history) - 1 - touched[-1]
        if since == 0:
            return "the finger was on the handle"
        return f"the finger had left the handle {since} step{'s' if since > 1 else ''} before"


def judge(spec: TaskSpec, history: list[dict], final: bool) -> Outcome:
    """Decide success from the per-step ground truth so far.

    ``history``: one dict per 10 Hz step with ``door_angle`` (rad), ``max_closing_speed``
    (rad/s, the largest closing speed within that step) and ``contact`` (bool).
    Open: success as soon as the door is fully open. Close: success when the door
    reaches closed without slamming; a slam (closing faster than SLAM_SPEED) is a
    failure. ``final`` marks the last step (time limit).
    """
    if not history:
        return Outcome(False, False, "")
    last = history[-1]
    touched = any(h["contact"] for h in history)
    if spec.goal == "open":
        if last["door_angle"] >= OPEN_ANGLE:
            return Outcome(True, True, "door fully open")
        if final:
            why = (
                "slipped off the handle"
                if touched and not last["contact"]
                else "door not open in time"
            )
            return Outcome(True, False, f"{why} (door at {last['door_angle']:.2f} rad)")
        return Outcome(False, False, "")
    if last["door_angle"] <= CLOSED_ANGLE:
        speed = max(h["max_closing_speed"] for h in history[-3:])
        if speed >= SLAM_SPEED:
            return Outcome(True, False, f"door slammed shut ({speed:.2f} rad/s)")
        return Outcome(True, True, "door closed without slamming")
    if final:
        return Outcome(
            True, False, f"door not closed in time (door at {last['door_angle']:.2f} rad)"
        )
    return Outcome(False, False, "")
