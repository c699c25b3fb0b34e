"""A robot backend and the STS pipeline stepped together, and episode recording.

:class:`SensorSession` is what every workflow program talks to: it steps the robot,
runs the STS image through :class:`backend.sts.StsProcessor` (re-referencing when the
sensor returns to tactile mode) and returns an :class:`Observation`. A
:class:`Recorder` turns observations into store episodes.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

import numpy as np

from backend.rig.robot import RobotBackend, RobotState, StsMode
from backend.sts.processor import StsProcessor

#: A workflow program: yields once per control period, returns its result.
Program = Generator[None, None, Any]


@dataclass
class Observation:
    """One control period's view of the rig."""

    state: RobotState
    wrench: np.ndarray  # (4,) unscaled F~ (Fx, Fy, Fz, tau_z); zeros in visual mode
    contact: bool  # the STS contact flag (False in visual mode)

    @property
    def pose(self) -> np.ndarray:
        """(7,) measured tool pose: xyz m, quaternion wxyz."""
        return np.concatenate([self.state.tool_pos, self.state.tool_quat])

    @property
    def desired(self) -> np.ndarray:
        return np.concatenate([self.state.desired_pos, self.state.desired_quat])


class SensorSession:
    """Owns nothing but steps a connected robot and an STS processor in lock-step."""

    def __init__(self, robot: RobotBackend, processor: StsProcessor | None = None) -> None:
        self.robot = robot
        self.sts = processor if processor is not None else StsProcessor()
        self.mode: StsMode = "tactile"
        self.last: Observation | None = None
        self.reference: np.ndarray | None = None

    def set_mode(self, mode: StsMode) -> None:
        """Switch the sensor. Back in tactile mode the tracker starts from the stored
        no-contact reference when there is one (the finger may already touch something
        when the operator switches), else from the first tactile frame."""
        if mode != self.mode and mode == "tactile":
            self.sts.reset(self.reference)
        self.robot.set_sts_mode(mode)
        self.mode = mode

    def restart(self, mode: StsMode = "tactile") -> None:
        """After a reset of the robot, with the finger touching nothing: a fresh tracker
        whose reference is a tactile frame taken now, then the sensor in ``mode``."""
        self.sts.reset()
        self.robot.set_sts_mode("tactile")
        self.mode = "tactile"
        self.reference = None
        self._observe(self.robot.state(images=True))
        if self.sts.reference_markers is not None:
            self.reference = np.array(self.sts.reference_markers, copy=True)
        if mode != "tactile":
            self.set_mode(mode)

    def step(self) -> Observation:
        state = self.robot.step()
        return self._observe(state)

    def observe(self) -> Observation:
        return self._observe(self.robot.state(images=True))

    def _observe(self, state: RobotState) -> Observation:
        wrench = np.zeros(4)
        contact = False
        if state.sts_mode == "tactile" and state.sts_rgb is not None:
            reading = self.sts.process(state.sts_rgb)
            wrench = np.asarray(reading.wrench, float)
            contact = bool(reading.contact)
        self.last = Observation(state, wrench, contact)
        return self.last


def run_headless(program: Program) -> Any:
    """Exhaust a program in this thread and return its result."""
    while True:
        try:
            next(program)
        except StopIteration as stop:
            return stop.value


def truth_json(truth: dict | None) -> dict | None:
    """Ground truth as JSON-ready values."""
    if truth is None:
        return None
    out: dict[str, Any] = {}
    for k, v in truth.items():
        out[k] = np.asarray(v).round(6).tolist() if isinstance(v, np.ndarray) else v
    return out


class Recorder:
    """Records one episode into the store, one step per observation.

    ``store`` None records nothing (dry runs). Images are stored when the state has them.
    """

    def __init__(
        self, store, *, kind: str, task: str, seed: int | None = None, **episode: Any
    ) -> None:
        self.store = store
        self.kind = kind
        self.task = task
        self.seed = seed
        self.episode_kwargs = episode
        self.episode_id: int | None = None
        self.t0 = 0.0
        self.count = 0

    def begin(self, obs: Observation) -> int | None:
        from backend import store as st

        self.t0 = obs.state.t
        if self.store is None:
            return None
        ep = st.begin_episode(
            self.store,
            kind=self.kind,
            task=self.task,
            seed=self.seed,
            start_joints=obs.state.q,
            start_tool_pose=obs.pose,
            **self.episode_kwargs,
        )
        self.episode_id = ep.id
        return ep.id

    def add(
        self, obs: Observation, action: np.ndarray | None, mode_label: StsMode | None = None
    ) -> None:
        from backend import store as st

        self.count += 1
        if self.store is None or self.episode_id is None:
            return
        images = {}
        if obs.state.wrist_rgb is not None:
            images["wrist"] = obs.state.wrist_rgb
        if obs.state.sts_rgb is not None:
            images["sts"] = obs.state.sts_rgb
        st.append_step(
            self.store,
            episode_id=self.episode_id,
            t=max(0.0, obs.state.t - self.t0),
            measured_pose=obs.pose,
            desired_pose=obs.desired,
            sts_mode=obs.state.sts_mode,
            action=action,
            joints=obs.state.q,
            mode_label=mode_label,
            wrench=obs.wrench,
            contact=obs.contact,
            ground_truth=truth_json(obs.state.truth),
            images=images,
        )

    def finish(self, outcome: str, reason: str | None = None, **kwargs: Any) -> None:
        from backend import store as st

        if self.store is None or self.episode_id is None:
            return
        st.finish_episode(
            self.store, episode_id=self.episode_id, outcome=outcome, failure_reason=reason, **kwargs
        )

    def abort(self, reason: str) -> None:
        from backend import store as st

        if self.store is not None and self.episode_id is not None:
            st.abort_episode(self.store, episode_id=self.episode_id, reason=reason)
