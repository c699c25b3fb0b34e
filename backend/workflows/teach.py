"""Kinesthetic teaching: freedrive, the STS in tactile mode, recording at 10 Hz.

Recording starts once the tool has moved ``start_threshold`` from where teaching began
(the paper says 0.5 mm; the released system uses 5 mm, our default); the joints at the
first recorded step are stored as the episode's start joints, which replays start from.
Each step stores the measured pose, the desired pose (in freedrive the controller's
carrot follows nothing, so it is the measured pose), the tool-frame delta from the
previous step's pose (the raw "action"), F~ and the contact flag, both images and, on
the twin, the ground truth.

Who moves the arm: on hardware a person; on the twin a hand target that pulls the wrist
through a spring, set each step by ``hand`` (the UI's dragged handle, an API call, or the
scripted :class:`sim.demonstrator.VirtualHuman`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from backend.workflows.session import Observation, Program, Recorder, SensorSession
from sim.tasks import MAX_STEPS, get_task, judge
from sim.transforms import tool_delta_between
from studio.configs import ConfigError


@dataclass(frozen=True)
class TeachSettings:
    start_threshold: float = 0.005  # m moved before recording starts
    max_steps: int = MAX_STEPS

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
    observations: list[Observation]


def teach_program(
    session: SensorSession,
    recorder: Recorder,
    *,
    hand: Callable[[Observation | None], tuple[np.ndarray, np.ndarray] | None] | None = None,
    stop: Callable[[], bool] | None = None,
    settings: TeachSettings = TeachSettings(),
) -> Program:
    """Teach one raw demo of ``recorder.task``; the robot must already be at the start.

    ``hand(last_obs)`` returns the twin's hand target for the coming step (or None to let
    go); ``stop()`` ends the demo early (the operator's Stop)."""
    robot = session.robot
    spec = get_task(recorder.task)
    robot.set_freedrive(True)
    session.restart("tactile")
    origin = session.observe()
    last: Observation | None = origin
    recorded: list[Observation] = []
    history: list[dict] = []
    outcome, reason = "unknown", None
    waited = 0
    try:
        while len(recorded) < settings.max_steps and waited < 10 * settings.max_steps:
            if stop is not None and stop():
                break
            if hand is not None:
                target = hand(last)
                robot.set_hand_target(*(target if target is not None else (None,)))
            obs = session.step()
            yield
            if not recorded:
                moved = float(np.linalg.norm(obs.state.tool_pos - origin.state.tool_pos))
                if moved < settings.start_threshold:
                    waited += 1
                    last = obs
                    continue
                recorder.begin(obs)
                action = np.zeros(6)
            else:
                prev = recorded[-1].state
                action = tool_delta_between(
                    prev.tool_pos, prev.tool_quat, obs.state.tool_pos, obs.state.tool_quat
                )
            recorder.add(obs, action=action, mode_label="tactile")
            recorded.append(obs)
            last = obs
            if obs.state.truth is not None and outcome == "unknown":
                history.append({**obs.state.truth, "contact": obs.state.truth["handle_contact"]})
                verdict = judge(spec, history, final=len(recorded) >= settings.max_steps)
                if verdict.done:
                    outcome, reason = (
                        ("success", None) if verdict.success else ("failure", verdict.reason)
                    )
            if outcome == "failure":
                break
            if outcome == "success" and (spec.goal == "close" or _finished(hand)):
                break
    finally:
        if hand is not None:
            robot.set_hand_target(None)
        robot.set_freedrive(False)
    if recorded:
        recorder.finish(outcome, reason)
    return TeachResult(recorder.episode_id, len(recorded), outcome, reason, recorded)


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

    def __call__(self, _obs: Observation | None) -> tuple[np.ndarray, np.ndarray]:
        if self.human.phase == "release":
            self.release_steps += 1
        return self.human.target(self.twin)

    def finished(self) -> bool:
        """True once the hand has let go and backed off (a few steps of release)."""
        return self.release_steps >= 3
