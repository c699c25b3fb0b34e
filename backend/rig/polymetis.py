"""The real Franka Panda through Polymetis (facebookresearch/fairo), an optional adapter.

Polymetis is not on PyPI (it comes with fairo's conda packages), so this module imports
it only in :meth:`PolymetisRobot.connect`, which raises RobotError saying how to get it
when it is missing. Cameras are :mod:`backend.rig.cameras` (as for panda-python: the
newest frame of a live camera, or a video file); the STS LED switch (visual/tactile) is
a callable you pass in (e.g. ``backend.rig.led``'s ``set_mode``; default: remember the
mode only).

Frames: Polymetis reports the flange ("ee") pose with quaternions x, y, z, w; the
rig's tool frame is the STS membrane, ``tool_offset`` (pos m, quat wxyz) from the
flange. This adapter converts both ways.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from backend.rig.cameras import CameraSet
from backend.rig.errors import CameraError, NotConnectedError, RobotError
from backend.rig.rigfile import DESIGN_STIFFNESS, CameraSpec
from backend.rig.robot import RobotBackend, RobotState
from sim.contract import CAMERAS, IMAGE_HEIGHT, IMAGE_WIDTH, StsMode
from sim.transforms import (
    compose_tool_delta,
    quat_conj,
    quat_mul,
    quat_to_mat,
    wxyz_from_xyzw,
    xyzw_from_wxyz,
)

log = logging.getLogger(__name__)

INSTALL_HINT = (
    "polymetis is not installed: it is not on PyPI; install fairo's polymetis "
    "(conda install -c pytorch -c fair-robotics -c aihabitat -c conda-forge polymetis) "
    "in this environment, or run with --robot twin"
)


@dataclass(frozen=True)
class PolymetisConfig:
    """ip/port: the Polymetis server. Gains: Cartesian impedance (N/m, Nm/rad) when stiff,
    DESIGN.md's (Polymetis' own defaults for the Panda). tool_offset_*: the STS membrane in
    the flange frame. cameras: OpenCV device ids."""

    ip: str = "localhost"
    port: int = 50051
    stiffness: tuple[float, ...] = DESIGN_STIFFNESS
    damping: tuple[float, ...] = (37.0, 37.0, 37.0, 2.0, 2.0, 2.0)
    tool_offset_pos: tuple[float, float, float] = (0.0, 0.0, 0.16)
    tool_offset_quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    wrist_camera: int | str | None = None
    sts_camera: int | str | None = None
    image_size: tuple[int, int] = (IMAGE_WIDTH, IMAGE_HEIGHT)  # width, height delivered to the rig
    task_start_joints: dict[str, tuple[float, ...]] | None = None
    sts_switch: Callable[[str], None] | None = None


def camera_specs(config: PolymetisConfig) -> dict[str, CameraSpec]:
    """The configured cameras: an int is a device index, ``/dev/...`` a V4L2 path,
    anything else a video file."""
    specs: dict[str, CameraSpec] = {}
    for name in CAMERAS:
        src = getattr(config, f"{name}_camera")
        if src is None:
            continue
        source = src if isinstance(src, int) or src.startswith("/dev/") else Path(src)
        specs[name] = CameraSpec(name, source, *config.image_size)
    return specs


class PolymetisRobot(RobotBackend):
    """See the module docstring. ``step()`` does not block: the rig paces at 10 Hz."""

    kind = "hardware"

    def __init__(self, config: PolymetisConfig | None = None) -> None:
        self.config = config or PolymetisConfig()
        self._robot: Any = None
        self._torch: Any = None
        self._cams = CameraSet(camera_specs(self.config))
        self._t0 = 0.0
        self.freedrive = False
        self.sts_mode: StsMode = "tactile"
        self._dpos = np.zeros(3)
        self._dquat = np.array([1.0, 0.0, 0.0, 0.0])

    # ------------------------------------------------------------ lifecycle
    def connect(self) -> None:
        try:
            import torch
            from polymetis import RobotInterface
        except ImportError as exc:
            raise RobotError(INSTALL_HINT) from exc
        self._torch = torch
        try:
            self._robot = RobotInterface(ip_address=self.config.ip, port=self.config.port)
        except Exception as exc:
            raise RobotError(
                f"could not reach the Polymetis server at {self.config.ip}:{self.config.port}: {exc}"
            ) from exc
        try:
            self._cams.open()
        except CameraError as exc:
            raise RobotError(str(exc)) from exc
        self._t0 = time.monotonic()
        self._hold_here()

    def disconnect(self) -> None:
        self._cams.close()
        self._robot = None

    @property
    def connected(self) -> bool:
        return self._robot is not None

    def _r(self) -> Any:
        if self._robot is None:
            raise NotConnectedError("the Panda is not connected; call connect() first")
        return self._robot

    # ------------------------------------------------------------ frames
    def _tool_from_flange(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        off = np.concatenate([c.tool_offset_pos, np.zeros(3)])
        p, _ = compose_tool_delta(pos, quat, off)
        return p, quat_mul(quat, np.asarray(c.tool_offset_quat, float))

    def _flange_from_tool(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        fq = quat_mul(quat, quat_conj(np.asarray(c.tool_offset_quat, float)))
        return pos - quat_to_mat(fq) @ np.asarray(c.tool_offset_pos, float), fq

    def _measured(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self._r().get_ee_pose()
        return self._tool_from_flange(np.asarray(pos, float), wxyz_from_xyzw(quat))

    # ------------------------------------------------------------ commands
    def _impedance(self, stiff: bool) -> None:
        t = self._torch
        kx = t.tensor(self.config.stiffness if stiff else (0.0,) * 6)
        kxd = t.tensor(self.config.damping if stiff else (0.0,) * 6)
        self._r().start_cartesian_impedance(Kx=kx, Kxd=kxd)

    def _hold_here(self) -> None:
        self._dpos, self._dquat = self._measured()
        self._impedance(True)
        self.freedrive = False

    def reset_task(self, task: str, seed: int) -> None:
        starts = self.config.task_start_joints or {}
        if task not in starts:
            raise RobotError(
                f"no start joints configured for task {task!r} on this robot "
                f"(configured: {', '.join(starts) or 'none'}); set task_start_joints"
            )
        self.move_to_joints(np.asarray(starts[task], float), task)

    def move_to_joints(self, q: np.ndarray, task: str | None = None) -> None:
        self._r().move_to_joint_positions(self._torch.tensor(np.asarray(q, float)))
        self._hold_here()

    def set_freedrive(self, on: bool) -> None:
        if on:
            self._impedance(False)
            self.freedrive = True
        else:
            self._hold_here()

    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None:
        self._dpos, self._dquat = np.asarray(pos, float), np.asarray(quat, float)
        fpos, fquat = self._flange_from_tool(self._dpos, self._dquat)
        t = self._torch
        self._r().update_desired_ee_pose(
            position=t.tensor(fpos), orientation=t.tensor(xyzw_from_wxyz(fquat))
        )

    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        pos, quat = compose_tool_delta(self._dpos, self._dquat, np.asarray(delta, float))
        self.set_desired_pose(pos, quat)
        return np.asarray(delta, float)

    def set_sts_mode(self, mode: StsMode) -> None:
        if self.config.sts_switch is not None:
            self.config.sts_switch(mode)
        self.sts_mode = mode

    # ------------------------------------------------------------ state
    def step(self) -> RobotState:
        return self.state(images=self.images_wanted)

    def state(self, images: bool = False) -> RobotState:
        rs = self._r().get_robot_state()
        pos, quat = self._measured()
        return RobotState(
            t=time.monotonic() - self._t0,
            q=np.asarray(rs.joint_positions, float),
            tool_pos=pos,
            tool_quat=quat,
            desired_pos=self._dpos.copy(),
            desired_quat=self._dquat.copy(),
            freedrive=self.freedrive,
            sts_mode=self.sts_mode,
            wrist_rgb=self._cams.read("wrist") if images else None,
            sts_rgb=self._cams.read("sts") if images else None,
        )
