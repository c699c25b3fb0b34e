"""What a robot backend provides to the rig and the workflows.

One small interface for the MuJoCo twin (:mod:`backend.rig.twin_robot`, the default
and what tests use), the real Panda through panda-python (:mod:`backend.rig.panda`) or
Polymetis (:mod:`backend.rig.polymetis`), and the hardware fakes under ``tests/``. Every call comes from the rig thread (or, in
headless scripts, the one thread that owns the backend); none is thread-safe.

Frames and units: world frame of the robot base, z up; poses are of the tool frame
(the STS membrane, +z out of it), position (3,) m and quaternion (4,) wxyz; actions are
tool-frame deltas (6,) (m, rotation vector rad). Images are (120, 212, 3) uint8 RGB.
These conventions are :mod:`sim.contract`'s.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from backend.rig.errors import NotSupportedError
from sim.contract import CONTROL_HZ, StsMode


@dataclass
class RobotState:
    """One snapshot after a control period."""

    t: float  # s since connect
    q: np.ndarray  # (7,) rad
    tool_pos: np.ndarray  # (3,) m
    tool_quat: np.ndarray  # (4,) wxyz
    desired_pos: np.ndarray
    desired_quat: np.ndarray
    freedrive: bool
    sts_mode: StsMode
    wrist_rgb: np.ndarray | None = None
    sts_rgb: np.ndarray | None = None
    truth: dict | None = None  # twin only: ground truth (contact, wrench, door angle/speed)
    #: (6,) estimated external wrench at the tool, tool frame (N, Nm); hardware that has one
    external_wrench: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


class RobotBackend(ABC):
    """A robot (or its twin) with an STS finger and a wrist camera."""

    #: "twin" or "hardware"; workflows use it to decide e.g. automatic success.
    kind: Literal["twin", "hardware"] = "hardware"
    control_hz: float = CONTROL_HZ
    #: set by the rig before each :meth:`step`: False while nobody watches or records a
    #: camera and no program runs, so :meth:`step` may skip rendering or reading them.
    images_wanted: bool = True
    #: set by the rig before each :meth:`step`: True while the rig runs in real time, no
    #: program runs and nothing records, so a simulated robot may skip its physics while
    #: nothing moves.
    idle: bool = False

    def sts_sensor(self) -> str | None:
        """What the STS frames come from, recorded in each episode's settings
        (``sts_optics``): a simulated sensor's optics preset (sim.sts.config.STS_OPTICS);
        None for a physical sensor."""
        return None

    @abstractmethod
    def connect(self) -> None: ...

    @abstractmethod
    def disconnect(self) -> None: ...

    @property
    @abstractmethod
    def connected(self) -> bool: ...

    @abstractmethod
    def reset_task(self, task: str, seed: int) -> None:
        """Put the scene in ``task``'s start state and the arm at the seeded start pose
        (twin); on hardware, move to the task's nominal start (operator resets the scene)."""

    @abstractmethod
    def move_to_joints(self, q: np.ndarray, task: str | None = None) -> None:
        """Go to joint angles ``q`` (7,) rad (a raw demo's start), stiff, at rest."""

    @abstractmethod
    def set_freedrive(self, on: bool) -> None: ...

    @abstractmethod
    def set_desired_pose(self, pos: np.ndarray, quat: np.ndarray) -> None: ...

    @abstractmethod
    def apply_action(self, delta: np.ndarray, strict: bool = False) -> np.ndarray:
        """Compose a tool-frame delta onto the desired pose; returns the delta applied
        after safety capping (that is what a recorder stores)."""

    @abstractmethod
    def set_sts_mode(self, mode: StsMode) -> None: ...

    @abstractmethod
    def step(self) -> RobotState:
        """Advance (twin) or wait for (hardware) one control period and return the state,
        images included."""

    @abstractmethod
    def state(self, images: bool = False) -> RobotState:
        """The latest state without advancing."""

    def reset_calibration(self, seed: int) -> None:
        """Put the membrane just short of the fixed calibration object (the glass knob),
        stiff. The twin locks the knob's door; on hardware the operator fixes the object
        and a stored calibration start pose is needed."""
        raise NotSupportedError(f"{type(self).__name__} has no calibration start pose configured")

    def set_hand_target(self, pos: np.ndarray | None, quat: np.ndarray | None = None) -> None:
        """Twin only: a simulated hand pulling the wrist (teach on the twin)."""
        raise NotSupportedError(
            f"{type(self).__name__} has no simulated hand; move the real arm by hand"
        )
