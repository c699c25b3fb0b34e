"""A stand-in for the real Panda + STS + wrist camera behind the RobotBackend interface.

Kinematic only: the measured tool pose moves a fixed fraction of the way to the desired
pose each control period (stiff) or stays put (freedrive); joints are a fixed home
configuration plus small offsets that follow the tool. Images: a grey wrist frame and a
synthetic STS frame (tests.fakes.sts_images.FakeSts, tactile or visual). Faults can be
injected (:meth:`FakePanda.inject_fault`) as a reported fault in ``state.extra`` or a
raised RobotError on the next step; :meth:`clear_fault` is what the rig's recover calls.
"""

from __future__ import annotations

import numpy as np

from backend.rig.errors import NotConnectedError, RobotError
from backend.rig.robot import RobotBackend, RobotState
from sim.contract import StsMode
from sim.tasks import TASKS, get_task
from sim.transforms import compose_tool_delta
from tests.fakes.sts_images import FakeSts

HOME_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
HOME_POS = np.array([0.46, 0.0, 0.40])
HOME_QUAT = np.array([0.0, 0.7071068, -0.7071068, 0.0])  # tool +z points down (world -z)
#: nominal start positions (m) per task on this fake rig
TASK_POS = {name: HOME_POS + np.array([0.1 * i, -0.05 * i, 0.0]) for i, name in enumerate(TASKS)}


class FakePanda(RobotBackend):
    """See the module docstring. ``follow``: fraction of the pose error closed per step."""

    kind = "hardware"

    def __init__(self, *, images: bool = True, follow: float = 0.5) -> None:
        self.images = images
        self.follow = follow
        self._connected = False
        self.sts = FakeSts(seed=1)
        self._frames = {"tactile": self.sts.tactile(), "visual": self.sts.visual()}
        self._wrist = np.full((120, 212, 3), 90, np.uint8)
        self.fault_on_step: str | None = None  # raise RobotError on the next step
        self.reported_fault: str | None = None  # report in state.extra until cleared
        self.commands: list[tuple] = []  # every command received, for tests
        self._reset_state(HOME_POS, HOME_QUAT)

    def _reset_state(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self.t = 0.0
        self.pos = np.array(pos, float)
        self.quat = np.array(quat, float)
        self.dpos = self.pos.copy()
        self.dquat = self.quat.copy()
        self.freedrive = False
        self.sts_mode: StsMode = "tactile"

    # ------------------------------------------------------------ lifecycle
    def connect(self) -> None:
        self._connected = True

    def disconnect(self) -> None:
        self._connected = False

    @property
    def connected(self) -> bool:
        return self._connected

    def _check(self) -> None:
        if not self._connected:
            raise NotConnectedError("the fake Panda is not connected; call connect() first")

    # ------------------------------------------------------------ commands
    def reset_task(self, task: str, seed: int) -> None:
        self._check()
        get_task(task)
        self.commands.append(("reset_task", task, seed))
        self._reset_state(TASK_POS[task], HOME_QUAT)

    def move_to_joints(self, q: np.ndarray, task: str | None = None) -> None:
        self._check()
        self.commands.append(("move_to_joints", np.asarray(q).tolist(), task))
        self._reset_state(HOME_POS, HOME_QUAT)

    def set_freedrive(self, on: bool) -> None:
        self._check()
        self.commands.append(("set_freedrive", on))
        self.freedrive = bool(on)
        if not on:
            self.dpos, self.dquat = self.pos.copy(), self.quat.copy()

    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self._check()
        self.commands.append(("set_desired_pose", np.asarray(pos).tolist()))
        self.dpos, self.dquat = np.array(pos, float), np.array(quat, float)

    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        self._check()
        self.commands.append(("apply_action", np.asarray(delta).tolist()))
        # the rig has capped and checked it already
        self.dpos, self.dquat = compose_tool_delta(self.dpos, self.dquat, np.asarray(delta, float))
        return np.asarray(delta, float)

    def set_sts_mode(self, mode: StsMode) -> None:
        self._check()
        self.sts_mode = mode

    # ------------------------------------------------------------ faults
    def inject_fault(self, reason: str, *, raise_on_step: bool = False) -> None:
        if raise_on_step:
            self.fault_on_step = reason
        else:
            self.reported_fault = reason

    def clear_fault(self) -> None:
        self.reported_fault = None
        self.fault_on_step = None

    # ------------------------------------------------------------ state
    def step(self) -> RobotState:
        self._check()
        if self.fault_on_step is not None:
            reason, self.fault_on_step = self.fault_on_step, None
            raise RobotError(f"reflex: {reason}")
        self.t += 1.0 / self.control_hz
        if not self.freedrive:
            self.pos = self.pos + self.follow * (self.dpos - self.pos)
            self.quat = self.dquat.copy()
        return self.state(images=self.images)

    def state(self, images: bool = False) -> RobotState:
        self._check()
        q = HOME_Q.copy()
        q[0] += float(self.pos[1] - HOME_POS[1])
        extra = {"fault": self.reported_fault} if self.reported_fault else {}
        return RobotState(
            t=self.t,
            q=q,
            tool_pos=self.pos.copy(),
            tool_quat=self.quat.copy(),
            desired_pos=self.dpos.copy(),
            desired_quat=self.dquat.copy(),
            freedrive=self.freedrive,
            sts_mode=self.sts_mode,
            wrist_rgb=self._wrist if images else None,
            sts_rgb=self._frames[self.sts_mode] if images else None,
            truth=None,
            extra=extra,
        )

    # test helper: someone moving the arm by hand in freedrive
    def push(self, delta_pos: np.ndarray) -> None:
        self.pos = self.pos + np.asarray(delta_pos, float)
