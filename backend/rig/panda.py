"""The real Franka Panda through panda-python (``panda_py``), described by a rig file.

panda-python (pip ``panda-python``, Apache-2.0) talks to the robot through libfranka
and runs its C++ controllers at 1 kHz in a thread of its own; this backend is what the
rig thread calls at 10 Hz. The package is imported in :meth:`PandaRobot.connect` only
(``robot.module`` in the rig file, default ``panda_py``), so the studio imports and
runs without it.

What it does with the robot:

- **Tool frame.** At connect the robot's end-effector frame is set to the STS membrane
  (libfranka ``set_ee``, computed from the flange offset ``tool.offset_*`` and the
  nominal end effector configured in Desk) and the stiffness frame K to the same frame
  (``set_k``), so the 1 kHz impedance acts at the membrane as on the twin, ``O_T_EE``
  is the rig's tool pose and ``K_F_ext_hat_K`` is the external wrench at the membrane in
  the tool frame.
- **Stiff:** ``controllers.CartesianImpedance`` with ``robot.stiffness`` (DESIGN's 750
  N/m, 15 Nm/rad), ``robot.damping_ratio`` and ``robot.nullspace_stiffness``; its
  null-space joint target is the joints of the last joint-space move (the task's start
  joints) or where the arm was when it last became stiff.
- **Freedrive:** panda-python's teaching mode (gravity compensation, joint damping
  ``robot.freedrive_damping``).
- **Joint moves** (``reset_task`` to ``start_joints.TASK``, ``move_to_joints``):
  ``move_to_joint_position`` at ``robot.speed_factor``; it blocks the rig thread until
  the arm is there (seconds), then the arm is stiff again at the new pose.
- **Faults.** panda-python recovers from errors by itself whenever a controller or a
  move starts; the studio wants an operator to decide. So once a fault is seen (the
  control loop stopped: a reflex, the network, the user stop; or the robot reports
  errors) this backend starts nothing until :meth:`clear_fault` (the rig's recover),
  which runs the recovery, reconnects if the connection was lost, and holds the arm
  where it is.
- **Sensors:** the wrist and STS cameras (:mod:`backend.rig.cameras`) and the STS LED
  switch (:mod:`backend.rig.led`) from the rig file.

Conventions: panda-python quaternions are x, y, z, w; the rig's are w, x, y, z.
libfranka poses are column-major 4x4 matrices flattened to 16 numbers.
"""

from __future__ import annotations

import dataclasses
import importlib
import logging
import time
from types import ModuleType
from typing import Any

import numpy as np

from backend.rig.cameras import CameraSet
from backend.rig.errors import LedError, NotConnectedError, NotSupportedError, RobotError
from backend.rig.led import LedSwitch, make_led_switch
from backend.rig.rigfile import CALIBRATION, RigFile
from backend.rig.robot import RobotBackend, RobotState
from sim.contract import StsMode
from sim.transforms import compose_tool_delta, mat_to_quat, quat_to_mat, xyzw_from_wxyz

log = logging.getLogger(__name__)

INSTALL_HINT = (
    "panda-python is not installed: .venv/bin/pip install panda-python (the build for your "
    "robot's libfranka version, see panda-python's README), or run with --robot twin"
)
#: robot modes in which the arm is not under our control
FAULT_MODES = ("kReflex", "kUserStopped")


def _homogeneous(pos: Any, quat_wxyz: Any) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = quat_to_mat(np.asarray(quat_wxyz, float))
    t[:3, 3] = np.asarray(pos, float)
    return t


def _from_colmajor(values: Any) -> np.ndarray:
    return np.asarray(values, float).reshape(4, 4).T


def _to_colmajor(mat: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(mat, float).T.reshape(16)]


def import_driver(module: str) -> ModuleType:
    """The panda-python module (``robot.module``); RobotError says how to install it."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module.startswith(exc.name):
            raise RobotError(INSTALL_HINT if module == "panda_py" else f"{module}: {exc}") from exc
        raise


class PandaRobot(RobotBackend):
    """See the module docstring. ``rig``: the validated rig file."""

    kind = "hardware"

    def __init__(self, rig: RigFile) -> None:
        self.rig = rig
        self.cfg = rig.robot
        self._mod: ModuleType | None = None
        self._controllers: ModuleType | None = None
        self._panda: Any = None
        self._ctrl: Any = None
        self._cams = CameraSet(rig.cameras)
        self._led: LedSwitch = make_led_switch(rig.led)
        self._t0 = 0.0
        self.freedrive = False
        self.sts_mode: StsMode = "tactile"
        self.fault: str | None = None
        self._dpos = np.zeros(3)
        self._dquat = np.array([1.0, 0.0, 0.0, 0.0])
        self._q_null = np.zeros(7)
        self._last: RobotState | None = None

    # ------------------------------------------------------------ lifecycle
    def connect(self) -> None:
        self._mod = import_driver(self.cfg.module)
        self._controllers = importlib.import_module(f"{self.cfg.module}.controllers")
        self._panda = self._open_robot()
        try:
            self._cams.open()
            self._led.open()
            self._led.set_mode(self.sts_mode)
        except Exception as exc:
            self.disconnect()
            raise RobotError(str(exc)) from exc
        self._t0 = time.monotonic()
        self._q_null = np.asarray(self._panda.get_state().q, float)
        self._stiff_here()

    def _open_robot(self) -> Any:
        assert self._mod is not None
        try:
            panda = self._mod.Panda(self.cfg.ip)
        except Exception as exc:
            raise RobotError(
                f"could not reach the Panda at {self.cfg.ip}: {exc} (is the robot on, FCI "
                "activated in Desk, the brakes open, and this machine on the robot's network?)"
            ) from exc
        try:
            self._set_tool_frame(panda)
        except RobotError:
            raise
        except Exception as exc:  # libfranka's errors reach Python as RuntimeError
            raise RobotError(f"setting the STS tool frame on the Panda failed: {exc}") from exc
        return panda

    def _set_tool_frame(self, panda: Any) -> None:
        """End-effector and stiffness frames at the STS membrane (see the module docstring)."""
        robot = panda.get_robot()
        robot.set_ee(_to_colmajor(np.eye(4)))
        f_t_ne = _from_colmajor(panda.get_state().F_T_EE)  # with NE_T_EE = I, F_T_EE = F_T_NE
        f_t_tool = _homogeneous(self.rig.tool_offset_pos, self.rig.tool_offset_quat)
        robot.set_ee(_to_colmajor(np.linalg.inv(f_t_ne) @ f_t_tool))
        robot.set_k(_to_colmajor(np.eye(4)))
        got = _from_colmajor(panda.get_state().F_T_EE)
        if not np.allclose(got, f_t_tool, atol=1e-4):  # 0.1 mm, 1e-4 rad
            raise RobotError(
                "the robot did not take the STS tool frame (F_T_EE differs from the "
                "rig file's tool.offset_*); check the end effector configured in Desk"
            )

    def disconnect(self) -> None:
        if self._panda is not None:
            try:
                self._panda.stop_controller()
            except Exception:
                log.exception("stopping the Panda's controller failed")
        self._ctrl = None
        self._panda = None
        self._cams.close()
        self._led.close()

    @property
    def connected(self) -> bool:
        return self._panda is not None

    def _p(self) -> Any:
        if self._panda is None:
            raise NotConnectedError("the Panda is not connected; call connect() first")
        return self._panda

    def _motion_allowed(self, what: str) -> Any:
        panda = self._p()
        if self.fault is not None:
            raise RobotError(f"cannot {what}: the Panda is faulted ({self.fault}); recover first")
        return panda

    # ------------------------------------------------------------ control modes
    def _measured_pose(self) -> tuple[np.ndarray, np.ndarray]:
        t = _from_colmajor(self._p().get_state().O_T_EE)
        return t[:3, 3].copy(), mat_to_quat(t[:3, :3])

    def _stiff_here(self) -> None:
        """Cartesian impedance (DESIGN's gains) holding the measured pose."""
        assert self._controllers is not None
        panda = self._p()
        self._dpos, self._dquat = self._measured_pose()
        ctrl = self._controllers.CartesianImpedance(
            impedance=np.diag(np.asarray(self.cfg.stiffness, float)),
            damping_ratio=self.cfg.damping_ratio,
            nullspace_stiffness=self.cfg.nullspace_stiffness,
            filter_coeff=1.0,
        )
        panda.start_controller(ctrl)
        self._ctrl = ctrl
        self.freedrive = False
        self._send()

    def _send(self) -> None:
        if self._ctrl is not None:
            self._ctrl.set_control(self._dpos, xyzw_from_wxyz(self._dquat), self._q_null)

    def set_freedrive(self, on: bool) -> None:
        panda = self._p()
        if self.fault is not None:
            # holding after a fault: the robot stopped itself; start nothing until recover
            if not on:
                self.freedrive = False
                return
            self._motion_allowed("start freedrive")
        if on:
            self._ctrl = None
            panda.teaching_mode(True, damping=np.asarray(self.cfg.freedrive_damping, float))
            self.freedrive = True
        elif self.freedrive or self._ctrl is None:
            panda.teaching_mode(False)
            self._q_null = np.asarray(panda.get_state().q, float)
            self._stiff_here()
        else:  # already stiff: hold where the arm is now
            self._dpos, self._dquat = self._measured_pose()
            self._send()

    def reset_task(self, task: str, seed: int) -> None:
        """Go to ``start_joints.TASK`` of the rig file (the operator resets the scene;
        ``seed`` has no meaning on hardware)."""
        if task not in self.rig.start_joints:
            configured = ", ".join(self.rig.start_joints) or "none"
            raise RobotError(
                f"no start joints for task {task!r} in {self.rig.path.name} (configured: "
                f"{configured}); add start_joints.{task} = [7 angles in rad]"
            )
        self.move_to_joints(np.asarray(self.rig.start_joints[task], float), task)

    def reset_calibration(self, seed: int) -> None:
        """Go to ``start_joints.calibration`` (the operator has fixed the calibration
        object; ``seed`` has no meaning on hardware)."""
        q = self.rig.start_joints.get(CALIBRATION)
        if q is None:
            raise NotSupportedError(
                f"no calibration start in {self.rig.path.name}; add start_joints.calibration "
                "= [7 angles in rad] with the membrane just short of the fixed glass knob"
            )
        self.move_to_joints(np.asarray(q, float))

    def move_to_joints(self, q: np.ndarray, task: str | None = None) -> None:
        panda = self._motion_allowed("move to joints")
        target = np.asarray(q, float).reshape(7)
        self._ctrl = None
        try:
            reached = panda.move_to_joint_position(target, speed_factor=self.cfg.speed_factor)
            panda.raise_error()
        except Exception as exc:
            self._record_fault(f"joint move failed: {exc}")
            raise RobotError(f"the joint move failed: {exc}") from exc
        self._q_null = target
        self._stiff_here()
        if not reached:
            off = float(np.max(np.abs(np.asarray(panda.get_state().q) - target)))
            raise RobotError(f"the joint move ended {off:.4f} rad from its target; the arm holds")

    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self._motion_allowed("move")
        self._dpos, self._dquat = np.asarray(pos, float).copy(), np.asarray(quat, float).copy()
        self._send()

    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        pos, quat = compose_tool_delta(self._dpos, self._dquat, np.asarray(delta, float))
        self.set_desired_pose(pos, quat)
        return np.asarray(delta, float)

    def set_sts_mode(self, mode: StsMode) -> None:
        try:
            self._led.set_mode(mode)
        except LedError as exc:
            raise RobotError(str(exc)) from exc
        self.sts_mode = mode

    # ------------------------------------------------------------ faults
    def _record_fault(self, reason: str) -> None:
        if self.fault is None:
            log.error("Panda fault: %s", reason)
            self.fault = reason
        self._ctrl = None

    def _check(self) -> None:
        """Raise RobotError when the control loop died or the robot reports an error."""
        panda = self._p()
        if self.fault is not None:
            return
        try:
            panda.raise_error()
        except Exception as exc:
            self._record_fault(f"the control loop stopped: {exc}")
            raise RobotError(self.fault or str(exc)) from exc
        if not panda.is_moving():
            self._record_fault("the Panda's controller stopped (user stop or reflex?)")
            raise RobotError(self.fault or "")

    def clear_fault(self) -> None:
        """The operator's recover: libfranka's error recovery (reconnecting when the
        connection was lost), then stiff where the arm is."""
        panda = self._p()
        try:
            panda.recover()
        except Exception as first:
            log.warning("recovery failed (%s); reconnecting to %s", first, self.cfg.ip)
            try:
                panda.stop_controller()
            except Exception:
                log.debug("stopping the old controller failed", exc_info=True)
            self._panda = self._open_robot()
            self._panda.recover()
        self.fault = None
        self._q_null = np.asarray(self._p().get_state().q, float)
        self._stiff_here()

    # ------------------------------------------------------------ state
    def step(self) -> RobotState:
        self._check()
        return self.state(images=self.images_wanted)

    def state(self, images: bool = False) -> RobotState:
        panda = self._p()
        try:
            s = panda.get_state()
        except Exception as exc:
            self._record_fault(f"cannot read the robot state: {exc}")
            if self._last is None:
                raise RobotError(self.fault or str(exc)) from exc
            return dataclasses.replace(
                self._last, freedrive=self.freedrive, extra={"fault": self.fault}
            )
        t = _from_colmajor(s.O_T_EE)
        mode = getattr(s.robot_mode, "name", str(s.robot_mode))
        if mode in FAULT_MODES or bool(s.current_errors):
            self._record_fault(f"the robot is in mode {mode} with errors {s.current_errors!r}")
        extra: dict[str, Any] = {"robot_mode": mode}
        if self.fault is not None:
            extra["fault"] = self.fault
        state = RobotState(
            t=time.monotonic() - self._t0,
            q=np.asarray(s.q, float),
            tool_pos=t[:3, 3].copy(),
            tool_quat=mat_to_quat(t[:3, :3]),
            desired_pos=self._dpos.copy(),
            desired_quat=self._dquat.copy(),
            freedrive=self.freedrive,
            sts_mode=self.sts_mode,
            wrist_rgb=self._cams.read("wrist") if images else None,
            sts_rgb=self._cams.read("sts") if images else None,
            external_wrench=np.asarray(s.K_F_ext_hat_K, float),
            extra=extra,
        )
        self._last = state
        return state
