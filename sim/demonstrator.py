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

It also feels the door, as a person does. Its plan never runs more than ``lead`` ahead
of the door (it waits for a door that lags); while the door stalls behind the plan (a
stiff self-closing spring near closed) it pulls harder along the arc's tangent, ramping
an extra hand-spring stretch ``effort`` at ``effort_rate`` (up to ``effort_max``), and
eases off once the door follows. And it presses in proportion to how hard it pulls, like
the grip-load coupling of a human grasp: at least ``pull / grip_friction``, where
``grip_friction`` is the friction the human relies on (below the real pad-on-handle
friction, a safety margin; the human never knows the true value), up to
``press_force_max``. Without this the pull along the arc was at most about
hand_stiffness x lead x handle radius (300 N/m x 0.05 rad x 0.36 m, ~5 N, less what the
finger creeps), below the 6-8 N that a 6-8 Nm/rad spring needs at closed (k x 0.35 rad
plus 0.15 Nm hinge friction, over the 0.36 m radius): the door never left its stop.
Even at 4 Nm/rad the open demos now pull 1-2 cm of extra stretch for a moment to break
the door away (one seed in 30 stalled there before).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.tasks import (
    CLOSED_ANGLE,
    MAX_STEPS,
    OPEN_ANGLE,
    EpisodeJudge,
    Outcome,
    get_task,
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
    #: 10 Hz steps over which the press ramps from the approach gap to its depth: a
    #: person presses in over about a second. In 6 steps the arm met the handle at
    #: 0.56 rad/s joint speed, an 18-20 N impact on FlatHandleClose against its 9.5 N
    #: median, and the tracker lost marker identities after it
    press_steps: int = 12
    open_target: float = OPEN_ANGLE + 0.06
    retreat: float = 0.05
    #: the pull of a door that does not follow grows this fast (m/s of hand-spring
    #: stretch along the arc: 0.03 m/s x 300 N/m = 9 N/s) ...
    effort_rate: float = 0.03
    #: ... up to this much extra stretch (m; 0.04 m x 300 N/m = 12 N more pull)
    effort_max: float = 0.04
    #: the friction coefficient the human counts on: it presses with at least its
    #: tangential pull / this (a grip safety margin below the handle's 0.8 and knob's 1.0)
    grip_friction: float = 0.6
    #: never presses harder than this, N (the finger's gel bottoms out near 18 N)
    press_force_max: float = 17.0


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


class VirtualHuman:
    """The hand's plan for one demonstration, one 10 Hz step at a time.

    ``start`` once after the twin is reset; then each step ``target`` gives the tool pose
    the hand pulls toward (feed it to :meth:`Twin.set_hand_target`) and ``phase`` says
    what it is doing (reach, press, move, release)."""

    def __init__(self, config: DemoConfig = DemoConfig()) -> None:
        self.config = config

    def start(self, twin: Twin, task: str, seed: int) -> None:
        self.spec = get_task(task)
        rng = np.random.default_rng(10_000 + seed)
        c = self.config
        s = c.skill_noise
        self.press = c.press_force * (1 + s * rng.uniform(-0.15, 0.15))  # N
        self.depth = self.press / twin.config.hand_stiffness
        self.door_speed = c.door_speed * (1 + s * rng.uniform(-0.25, 0.25))
        self.wobble = s * rng.uniform(-0.006, 0.006, size=3)  # a consistent aiming error, m
        self.twist = s * rng.uniform(-0.05, 0.05)  # rad about the tool z
        self.target_pos = twin.tool_pose()[0]
        self.phase = "reach"
        self.schedule = twin.doors.angle(self.spec.door)
        self.pressed_steps = 0
        self.release_from = self.target_pos.copy()
        self.effort = 0.0  # extra pull along the arc, m of hand-spring stretch
        self.hand_stiffness = twin.config.hand_stiffness

    def _feel_the_door(self, lag: float, speed: float) -> None:
        """Pull harder while the door stalls behind the plan, ease off once it follows.

        ``lag``: how far (rad) the plan is ahead of the door, ``speed``: the door's speed
        (rad/s), both counted along the direction it is to move."""
        c = self.config
        step = c.effort_rate * 0.1
        if lag >= 0.8 * c.lead and speed < 0.3 * self.door_speed:
            self.effort = min(self.effort + step, c.effort_max)
        elif lag < 0.5 * c.lead or speed > 1.5 * self.door_speed:
            self.effort = max(self.effort - step, 0.0)

    def _arc_tangent(self, twin: Twin, angle: float) -> np.ndarray:
        """Unit direction in which the handle's contact point moves as the door opens."""
        eps = 1e-3
        p1, _ = twin.doors.contact_point(self.spec.door, angle + eps)
        p0, _ = twin.doors.contact_point(self.spec.door, angle - eps)
        d = p1 - p0
        return d / max(float(np.linalg.norm(d)), 1e-12)

    def _radius(self, twin: Twin) -> float:
        """The contact point's distance from the hinge (m): door angle to arc length."""
        point, _ = twin.doors.contact_point(self.spec.door)
        hinge, rot = twin.doors.hinge_frame(self.spec.door)
        r = point - hinge
        axis = rot[:, 2]
        return float(np.linalg.norm(r - (r @ axis) * axis))

    def _quat(self, normal: np.ndarray) -> np.ndarray:
        return quat_mul(
            tool_quat_for_press(normal), rotvec_to_quat(np.array([0.0, 0.0, self.twist]))
        )

    def target(self, twin: Twin) -> tuple[np.ndarray, np.ndarray]:
        """The hand's target tool pose (pos (3,) m, quat (4,) wxyz, world) for this step."""
        c, spec = self.config, self.spec
        theta = twin.doors.angle(spec.door)
        point, normal = twin.doors.contact_point(spec.door)
        quat = self._quat(normal)
        if self.phase == "reach":
            goal = point - (c.approach_gap + 0.01) * normal + self.wobble
            step = goal - self.target_pos
            dist = float(np.linalg.norm(step))
            self.target_pos = self.target_pos + step * min(
                1.0, c.reach_speed * 0.1 / max(dist, 1e-9)
            )
            if dist < 0.002:
                self.phase = "press"
        elif self.phase == "press":
            self.pressed_steps += 1
            frac = min(1.0, self.pressed_steps / c.press_steps)
            self.target_pos = (
                point
                + (-c.approach_gap * (1 - frac) + self.depth * frac) * normal
                + self.wobble * (1 - frac)
            )
            if self.pressed_steps >= c.press_steps + 2:
                self.phase = "move"
        elif self.phase == "move":
            direction = 1.0 if spec.goal == "open" else -1.0
            goal_angle = c.open_target if spec.goal == "open" else 0.0
            self.schedule += direction * self.door_speed * 0.1
            self.schedule = (
                min(self.schedule, goal_angle) if direction > 0 else max(self.schedule, goal_angle)
            )
            # the plan waits for a door that lags: never more than ``lead`` ahead of it
            self.schedule = (
                min(self.schedule, theta + c.lead)
                if direction > 0
                else max(self.schedule, theta - c.lead)
            )
            ahead = float(np.clip(self.schedule - theta, -c.lead, c.lead))
            p_ahead, n_ahead = twin.doors.contact_point(spec.door, theta + ahead)
            tangent = self._arc_tangent(twin, theta + ahead) * direction
            self._feel_the_door(direction * ahead, direction * twin.doors.speed(spec.door))
            # grip-load coupling: press at least as hard as the pull needs to not slip
            pull = self.hand_stiffness * (abs(ahead) * self._radius(twin) + self.effort)
            press = min(max(self.press, pull / c.grip_friction), c.press_force_max)
            depth = max(self.depth, press / self.hand_stiffness)
            self.target_pos = p_ahead + depth * n_ahead + self.effort * tangent
            quat = self._quat(n_ahead)
            done_open = spec.goal == "open" and theta >= c.open_target - 0.02
            done_close = (
                spec.goal == "close"
                and theta <= CLOSED_ANGLE
                and abs(twin.doors.speed(spec.door)) < 0.05
            )
            if done_open or done_close:
                self.phase = "release"
                self.release_from = self.target_pos.copy()
        else:  # release: back off along the press direction
            self.target_pos = self.release_from - c.retreat * normal
        return self.target_pos.copy(), quat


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
        human = VirtualHuman(self.config)
        human.start(twin, task, seed)
        twin.set_freedrive(True)
        result = DemoResult(task, seed, twin.q())
        verdicts = EpisodeJudge(spec)
        outcome = Outcome(False, False, "")
        for i in range(MAX_STEPS):
            twin.set_hand_target(*human.target(twin))
            twin.step_control()
            truth = twin.ground_truth()
            pos, tq = twin.tool_pose()
            step_rec = DemoStep(i, human.phase, twin.q(), pos, tq, truth)
            result.steps.append(step_rec)
            if on_step is not None:
                on_step(step_rec)
            outcome = verdicts.add(truth, final=i == MAX_STEPS - 1)
            if outcome.done and (human.phase == "release" or not outcome.success):
                break
        twin.set_hand_target(None)
        twin.set_freedrive(False)
        result.outcome = outcome
        return result
