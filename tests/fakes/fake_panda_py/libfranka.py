"""The part of ``panda_py.libfranka`` that the studio uses: RobotMode, RobotState, Robot.

Poses are libfranka's column-major 4x4 matrices flattened to 16 numbers.
"""

from __future__ import annotations

import enum
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from tests.fakes.fake_panda_py import FakeArm


class RobotMode(enum.Enum):
    """libfranka's robot modes (same member names; ``.name`` is what the studio reads)."""

    kOther = 0
    kIdle = 1
    kMove = 2
    kGuiding = 3
    kReflex = 4
    kUserStopped = 5
    kAutomaticErrorRecovery = 6


class Errors:
    """Active errors: falsy when there are none, like libfranka's."""

    def __init__(self, active: tuple[str, ...] = ()) -> None:
        self.active = active

    def __bool__(self) -> bool:
        return bool(self.active)

    def __repr__(self) -> str:
        return "[" + ", ".join(f'"{a}"' for a in self.active) + "]"


def colmajor(mat: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(mat, float).T.reshape(16)]


class RobotState:
    """A copy of the robot's state (the attributes the studio reads)."""

    def __init__(self, arm: FakeArm) -> None:
        f_t_ee = arm.F_T_NE @ arm.NE_T_EE
        o_t_ee = arm.flange() @ f_t_ee
        self.q = [float(x) for x in arm.q]
        self.dq = [0.0] * 7
        self.O_T_EE = colmajor(o_t_ee)
        self.F_T_EE = colmajor(f_t_ee)
        self.EE_T_K = colmajor(arm.EE_T_K)
        self.K_F_ext_hat_K = [float(x) for x in arm.wrench]
        rot = o_t_ee[:3, :3]
        self.O_F_ext_hat_K = [
            float(x) for x in np.concatenate([rot @ arm.wrench[:3], rot @ arm.wrench[3:]])
        ]
        self.robot_mode = arm.mode
        self.current_errors = Errors(arm.errors)


class Robot:
    """``libfranka.Robot`` as ``Panda.get_robot()`` hands it out."""

    def __init__(self, arm: FakeArm, owner: Any) -> None:
        self._arm = arm
        self._owner = owner

    def _idle(self, what: str) -> None:
        if self._owner.is_moving():
            # libfranka: "Cannot set ... while a motion is running" (a CommandException)
            raise RuntimeError(f"libfranka: {what} rejected: a controller is running")

    def set_ee(self, NE_T_EE: list[float]) -> None:
        self._idle("set_ee")
        self._arm.NE_T_EE = np.asarray(NE_T_EE, float).reshape(4, 4).T.copy()

    def set_k(self, EE_T_K: list[float]) -> None:
        self._idle("set_k")
        self._arm.EE_T_K = np.asarray(EE_T_K, float).reshape(4, 4).T.copy()

    def read_once(self) -> RobotState:
        self._arm.check_reachable()
        return RobotState(self._arm)

    def server_version(self) -> int:
        return 5
