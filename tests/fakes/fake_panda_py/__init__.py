"""A fake of the part of panda-python (``panda_py``) that ``backend.rig.panda`` calls.

Shaped after panda-python 1.1.1's classes and methods (names, parameters and
conventions: quaternions x, y, z, w; libfranka's column-major 4x4 poses;
``start_controller``, ``teaching_mode`` and ``move_to_joint_position`` run libfranka's
automatic error recovery first, as the real ones do; ``set_ee`` is refused while a
controller runs). ``tests/rig/test_rig_panda_api.py`` compares these names with the
installed package when it is importable. Select it with ``robot.module =
"tests.fakes.fake_panda_py"`` in a rig file.

The arm behind it (:class:`FakeArm`, one per hostname in :data:`ARMS`, surviving
reconnects like a real arm) is kinematic: a made-up, exactly invertible map from joints
to the flange pose (1 rad per m or rad of tool motion on joints 1-6, joint 7 is pure
null space); under Cartesian impedance the end-effector frame reaches its target at
once, with the null-space joint target honoured; in teaching mode it stays where a test
:meth:`FakeArm.push` es it. The flange-to-nominal-end-effector transform is a Franka
Hand's (0.1034 m along z, -45 deg about z), so a backend that ignores it is caught.

Faults: :meth:`FakeArm.unplug` (the network goes: the control loop dies with a libfranka
timeout and every read fails until :meth:`FakeArm.replug`), :meth:`FakeArm.reflex`
(a collision reflex: the controller stops, robot mode kReflex until recovered).
"""

from __future__ import annotations

import numpy as np

from tests.fakes.fake_panda_py import controllers, libfranka

__version__ = "1.1.1"
__all__ = ["ARMS", "FakeArm", "Panda", "arm", "controllers", "libfranka"]

#: joints (rad) at which the flange is at FLANGE_POS, pointing down
Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
FLANGE_POS = np.array([0.46, 0.0, 0.60])
FLANGE_ROT = np.diag([1.0, -1.0, -1.0])  # flange z points down (world -z)
#: 6x7: tool twist (m, rad) per joint offset; joint 7 moves nothing (null space)
J = np.hstack([np.eye(6), np.zeros((6, 1))])
J_PINV = np.linalg.pinv(J)
NULL = np.eye(7) - J_PINV @ J


def _rotvec_mat(v: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.eye(3)
    k = np.asarray(v, float) / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _mat_rotvec(r: np.ndarray) -> np.ndarray:
    cos = np.clip((np.trace(r) - 1) / 2, -1.0, 1.0)
    angle = float(np.arccos(cos))
    if angle < 1e-12:
        return np.zeros(3)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return w / (2 * np.sin(angle)) * angle


def quat_xyzw_to_mat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _pose(rot: np.ndarray, pos: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, pos
    return t


HAND_F_T_NE = _pose(_rotvec_mat(np.array([0.0, 0.0, -np.pi / 4])), np.array([0.0, 0.0, 0.1034]))


class FakeArm:
    """The physical arm behind a hostname (see the module docstring)."""

    def __init__(self, hostname: str) -> None:
        self.hostname = hostname
        self.q = Q0.copy()
        self.F_T_NE = HAND_F_T_NE.copy()
        self.NE_T_EE = np.eye(4)
        self.EE_T_K = np.eye(4)
        self.wrench = np.zeros(6)  # K_F_ext_hat_K: N, Nm in the stiffness frame
        self.mode = libfranka.RobotMode.kIdle
        self.errors: tuple[str, ...] = ()
        self.plugged = True
        self.controller: object | None = None  # CartesianImpedance, "teaching" or None
        self.last_error: str | None = None
        self.joint_moves: list[np.ndarray] = []
        self.recoveries = 0

    # ------------------------------------------------------------ kinematics
    def flange(self, q: np.ndarray | None = None) -> np.ndarray:
        xi = J @ ((self.q if q is None else q) - Q0)
        return _pose(FLANGE_ROT @ _rotvec_mat(xi[3:]), FLANGE_POS + xi[:3])

    def _joints_for_flange(self, flange: np.ndarray, q_null: np.ndarray) -> np.ndarray:
        xi = np.concatenate(
            [flange[:3, 3] - FLANGE_POS, _mat_rotvec(FLANGE_ROT.T @ flange[:3, :3])]
        )
        return Q0 + J_PINV @ xi + NULL @ (q_null - Q0)

    def follow(self) -> None:
        """Under Cartesian impedance: the end-effector frame at its target."""
        ctrl = self.controller
        if not isinstance(ctrl, controllers.CartesianImpedance) or ctrl.target is None:
            return
        pos, xyzw, q_null = ctrl.target
        ee = _pose(quat_xyzw_to_mat(xyzw), pos)
        flange = ee @ np.linalg.inv(self.F_T_NE @ self.NE_T_EE)
        self.q = self._joints_for_flange(flange, q_null)

    # ------------------------------------------------------------ test controls
    def push(self, delta_pos: np.ndarray) -> None:
        """Someone moves the limp arm by hand (teaching mode only)."""
        assert self.controller == "teaching", "push the arm in teaching mode (freedrive)"
        f = self.flange()
        f[:3, 3] += np.asarray(delta_pos, float)
        self.q = self._joints_for_flange(f, self.q)

    def _die(self, error: str) -> None:
        if self.controller is not None:
            self.last_error = error
        self.controller = None

    def unplug(self) -> None:
        self.plugged = False
        self._die("libfranka: UDP receive: Timeout")

    def replug(self) -> None:
        self.plugged = True

    def reflex(self, what: str = "cartesian_reflex") -> None:
        self.mode = libfranka.RobotMode.kReflex
        self.errors = (what,)
        self._die(f'libfranka: Motion aborted by reflex! ["{what}"]')

    def check_reachable(self) -> None:
        if not self.plugged:
            raise RuntimeError(f"libfranka: Network: Connection to {self.hostname} timed out")

    def recover(self) -> None:
        self.check_reachable()
        if self.errors or self.mode == libfranka.RobotMode.kReflex:
            self.recoveries += 1
        self.errors = ()
        self.mode = libfranka.RobotMode.kIdle


#: the arms by hostname; :func:`arm` adds one on first use
ARMS: dict[str, FakeArm] = {}


def arm(hostname: str) -> FakeArm:
    if hostname not in ARMS:
        ARMS[hostname] = FakeArm(hostname)
    return ARMS[hostname]


class Panda:
    """``panda_py.Panda``: connects in the constructor, like the real one."""

    def __init__(self, hostname: str, name: str = "panda", realtime_config: object = None) -> None:
        self._arm = arm(hostname)
        self._arm.check_reachable()
        self.name = name
        self._robot = libfranka.Robot(self._arm, self)

    @property
    def q(self) -> np.ndarray:
        return np.array(self.get_state().q)

    def get_robot(self) -> libfranka.Robot:
        return self._robot

    def get_state(self) -> libfranka.RobotState:
        self._arm.check_reachable()
        self._arm.follow()
        return libfranka.RobotState(self._arm)

    def is_moving(self) -> bool:
        return self._arm.controller is not None

    def raise_error(self) -> None:
        err, self._arm.last_error = self._arm.last_error, None
        if err is not None:
            raise RuntimeError(err)

    def recover(self) -> None:
        self._arm.recover()

    def start_controller(self, controller: controllers.TorqueController) -> None:
        self.stop_controller()
        self._arm.recover()  # the real start_controller recovers automatically
        self._arm.controller = controller
        self._arm.mode = libfranka.RobotMode.kMove

    def stop_controller(self) -> None:
        self._arm.controller = None
        if self._arm.mode in (libfranka.RobotMode.kMove, libfranka.RobotMode.kGuiding):
            self._arm.mode = libfranka.RobotMode.kIdle

    def teaching_mode(self, active: bool, damping: np.ndarray | None = None) -> None:
        self.stop_controller()
        self._arm.recover()
        if active:
            self._arm.controller = "teaching"
            self._arm.mode = libfranka.RobotMode.kMove

    def move_to_joint_position(
        self,
        positions: np.ndarray,
        speed_factor: float = 0.2,
        stiffness: np.ndarray | None = None,
        damping: np.ndarray | None = None,
        dq_threshold: float = 0.001,
        success_threshold: float = 0.01,
    ) -> bool:
        """Blocks until there (the fake: at once); True when within the threshold."""
        self.stop_controller()
        self._arm.recover()
        target = np.asarray(positions, float).reshape(7)
        self._arm.joint_moves.append(target.copy())
        self._arm.q = target.copy()
        return True
