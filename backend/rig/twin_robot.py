"""The MuJoCo twin as a :class:`~backend.rig.robot.RobotBackend`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from backend.rig.errors import NotConnectedError
from backend.rig.robot import RobotBackend, RobotState
from sim.contract import StsMode

if TYPE_CHECKING:
    from sim.twin import Twin


class TwinRobot(RobotBackend):
    """Wraps :class:`sim.twin.Twin`; the twin is created on connect() in the calling
    thread (MuJoCo's GL context belongs to that thread)."""

    kind = "twin"

    def __init__(self, render: bool = True, twin_config=None) -> None:
        self.render = render
        self._config = twin_config
        self.twin: Twin | None = None

    # ------------------------------------------------------------ lifecycle
    def connect(self) -> None:
        if self.twin is None:
            from sim.twin import Twin, TwinConfig

            self.twin = Twin(self._config or TwinConfig())

    def disconnect(self) -> None:
        if self.twin is not None:
            self.twin.close()
            self.twin = None

    @property
    def connected(self) -> bool:
        return self.twin is not None

    def sts_sensor(self) -> str | None:
        from sim.twin import TwinConfig

        config = self.twin.config if self.twin is not None else self._config or TwinConfig()
        return config.sts_optics_name()

    def _tw(self):
        if self.twin is None:
            raise NotConnectedError("the twin is not connected; call connect() first")
        return self.twin

    # ------------------------------------------------------------ commands
    def reset_task(self, task: str, seed: int) -> None:
        self._tw().reset(task, seed)

    def reset_calibration(self, seed: int) -> None:
        self._tw().reset_calibration(seed)

    def move_to_joints(self, q: np.ndarray, task: str | None = None) -> None:
        self._tw().reset_to_joints(q, task=task)

    def set_freedrive(self, on: bool) -> None:
        self._tw().set_freedrive(on)

    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self._tw().set_desired_pose(pos, quat)

    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        return self._tw().apply_action(delta, strict=strict)

    def set_sts_mode(self, mode: StsMode) -> None:
        self._tw().set_sts_mode(mode)

    def set_hand_target(self, pos: np.ndarray | None, quat: np.ndarray | None = None) -> None:
        self._tw().set_hand_target(pos, quat)

    def step(self) -> RobotState:
        tw = self._tw()
        tw.may_rest = self.idle  # nothing records or runs: the physics may rest
        tw.step_control()
        return self.state(images=self.render and self.images_wanted)

    def state(self, images: bool = False) -> RobotState:
        tw = self._tw()
        pos, quat = tw.tool_pose()
        dpos, dquat = tw.desired_pose()
        return RobotState(
            t=tw.data.time,
            q=tw.q(),
            tool_pos=pos,
            tool_quat=quat,
            desired_pos=dpos,
            desired_quat=dquat,
            freedrive=tw.freedrive,
            sts_mode=tw.sts_mode,
            wrist_rgb=tw.render_wrist() if images else None,
            sts_rgb=tw.render_sts() if images else None,
            truth=tw.ground_truth(),
        )
