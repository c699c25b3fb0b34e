"""A scripted "virtual human" that teaches the compliant arm kinesthetically.

The arm is in freedrive (gravity-compensated, limp). The human holds the wrist and
pulls it through a spring-damper toward a moving target tool pose
(:meth:`sim.twin.Twin.set_hand_target`), never touching the finger, so the STS feels
only the finger-handle contact. Per task it reaches toward the handle (with noise),
presses it, drags the door along its arc by friction with the handle (the
"press and pull" of the paper) and lets go.

The human watches the door: each 10 Hz step it aims at the handle's contact point
for the door angle just ahead of the current one (by at most ``lead`` rad), pushed
``press_force / hand_stiffness`` past the surface so that its spring presses with
about ``press_force``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.tasks import (
    CLOSED_ANGLE,
    MAX_STEPS,
    OPEN_ANGLE,
    Outcome,
    get_task,
    judge,
    tool_quat_for_press,
)
from sim.transforms import quat_mul, rotvec_to_quat
from sim.twin import Twin


@dataclass(frozen=True)
class DemoConfig:
    """How the virtual human moves. Forces in N, speeds in m/s and rad/s."""

    skill_noise: float = 0.3  # 0 = the same motion every time; 1 = clumsy
    press_force: float = 11.0
    reach_speed: float = 0.12
    door_speed: float = 0.16
    lead: float = 0.05
    approach_gap: float = 0.012  # stop this far before the contact point, then press
    open_target: float = OPEN_ANGLE + 0.08
    retreat: float = 0.05


@dataclass
class DemoStep:
    """What happened in one 10 Hz step (after it)."""

    index: int
    phase: str
    q: np.ndarray
    tool_pos: np.ndarray
    tool_quat: np.ndarray
    truth: dict


@dataclass
class DemoResult:
    task: str
    seed: int
    start_q: np.ndarray
    steps: list[DemoStep] = field(default_factory=list)
    outcome: Outcome | None = None


class ScriptedDemonstrator:
    """Drives a :class:`Twin` in freedrive through one demonstration of a task."""

    def __init__(self, twin: Twin, config: DemoConfig = DemoConfig()) -> None:
        self.twin = twin
        self.config = config

    def run(
        self,
        task: str,
        seed: int,
        on_step: Callable[[DemoStep], None] | None = None,
        reset: bool = True,
    ) -> DemoResult:
        """Reset the twin to ``task``/``seed`` (unless ``reset`` is False), teach, and judge.

        ``on_step`` is called after every 10 Hz step (e.g. to record images)."""
        spec = get_task(task)
        twin = self.twin
        if reset:
            twin.reset(task, seed)
        rng = np.random.default_rng(10_000 + seed)
        c = self.config
        s = c.skill_noise
        press = c.press_force * (1 + s * rng.uniform(-0.15, 0.15))
        door_speed = c.door_speed * (1 + s * rng.uniform(-0.25, 0.25))
        depth = press / twin.config.hand_stiffness
        wobble = s * rng.uniform(-0.006, 0.006, size=3)  # a consistent aiming error, m
        twist = s * rng.uniform(-0.05, 0.05)  # rad about the tool z
        twin.set_freedrive(True)
        result = DemoResult(task, seed, twin.q())
        target_pos = twin.tool_pose()[0]
        phase = "reach"
        schedule = twin.doors.angle(spec.door)
        pressed_steps = 0
        release_from = target_pos.copy()
        history: list[dict] = []
        outcome = Outcome(False, False, "")
        for i in range(MAX_STEPS):
            theta = twin.doors.angle(spec.door)
            point, normal = twin.doors.contact_point(spec.door)
            quat = quat_mul(
                tool_quat_for_press(normal), rotvec_to_quat(np.array([0.0, 0.0, twist]))
            )
            if phase == "reach":
                goal = point - (c.approach_gap + 0.01) * normal + wobble
                step = goal - target_pos
                dist = float(np.linalg.norm(step))
                target_pos = target_pos + step * min(1.0, c.reach_speed * 0.1 / max(dist, 1e-9))
                target_quat = quat
                if dist < 0.002:
                    phase = "press"
            elif phase == "press":
                pressed_steps += 1
                frac = min(1.0, pressed_steps / 6)
                target_pos = (
                    point
                    + (-c.approach_gap * (1 - frac) + depth * frac) * normal
                    + wobble * (1 - frac)
                )
                target_quat = quat
                if pressed_steps >= 8:
                    phase = "move"
            elif phase == "move":
                direction = 1.0 if spec.goal == "open" else -1.0
                schedule += direction * door_speed * 0.1
                goal_angle = c.open_target if spec.goal == "open" else 0.0
                schedule = min(schedule, goal_angle) if direction > 0 else max(schedule, goal_angle)
                ahead = float(np.clip(schedule - theta, -c.lead, c.lead))
                p_ahead, n_ahead = twin.doors.contact_point(spec.door, theta + ahead)
                target_pos = p_ahead + depth * n_ahead
                target_quat = quat_mul(
                    tool_quat_for_press(n_ahead), rotvec_to_quat(np.array([0.0, 0.0, twist]))
                )
                done_open = spec.goal == "open" and theta >= c.open_target - 0.02
                done_close = (
                    spec.goal == "close"
                    and theta <= CLOSED_ANGLE
                    and abs(twin.doors.speed(spec.door)) < 0.05
                )
                if done_open or done_close:
                    phase = "release"
                    release_from = target_pos.copy()
            else:  # release: back off along the press direction
                target_pos = release_from - c.retreat * normal
                target_quat = quat
            twin.set_hand_target(target_pos, target_quat)
            twin.step_control()
            truth = twin.ground_truth()
            history.append({**truth, "contact": truth["handle_contact"]})
            pos, tq = twin.tool_pose()
            step_rec = DemoStep(i, phase, twin.q(), pos, tq, truth)
            result.steps.append(step_rec)
            if on_step is not None:
                on_step(step_rec)
            outcome = judge(spec, history, final=i == MAX_STEPS - 1)
            if outcome.done and (phase == "release" or not outcome.success):
                break
        twin.set_hand_target(None)
        twin.set_freedrive(False)
        result.outcome = outcome
        return result
