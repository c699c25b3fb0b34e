"""The robot as programs and operator commands see it: every command safety-checked.

:class:`GuardedRobot` wraps the rig's :class:`~backend.rig.robot.RobotBackend` and runs
the :class:`~backend.rig.safety.SafetyLimits` checks before forwarding a command; a
refused command raises :class:`~backend.rig.safety.SafetyError` and changes nothing.
It has no ``step()``: the rig steps the backend once per control period. Like the
backend it is used from the rig thread only.
"""

from __future__ import annotations

import contextlib

import numpy as np

from backend.rig.errors import SafetyError
from backend.rig.robot import RobotBackend, RobotState
from backend.rig.safety import SafetyLimits
from backend.rig.tactile import TactileChannel
from sim.contract import STS_MODES


class GuardedRobot:
    """Safety-checked commands for the rig thread (see the module docstring).

    Poses: tool frame in the base frame, position (3,) m, quaternion (4,) wxyz.
    Actions: tool-frame delta (6,) m and rotation vector rad.
    """

    def __init__(
        self, backend: RobotBackend, limits: SafetyLimits, tactile: TactileChannel
    ) -> None:
        self.backend = backend  # bypasses the safety checks: read-only use
        self.limits = limits
        self.tactile = tactile
        #: the delta applied by the last apply_action in this period (the recorder stores it)
        self.last_action: np.ndarray | None = None
        #: the scene as the last reset left it, whoever reset it (operator or program):
        #: the task (None for the calibration set-up or unknown), its seed, and a count of
        #: resets (snapshots carry it so views can follow a reset to the same task)
        self.task: str | None = None
        self.seed: int | None = None
        self.resets = 0

    @property
    def kind(self) -> str:
        return self.backend.kind

    @property
    def control_hz(self) -> float:
        return float(self.backend.control_hz)

    def state(self, images: bool = False) -> RobotState:
        return self.backend.state(images=images)

    # ------------------------------------------------------------ resets
    def reset_task(self, task: str, seed: int) -> None:
        """Scene in ``task``'s start state, arm at the seeded start pose (twin), stiff."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise SafetyError(f"seed must be an integer, got {seed!r}")
        self.backend.reset_task(task, int(seed))
        self.tactile.reset()
        self.task, self.seed, self.resets = task, int(seed), self.resets + 1

    def reset_calibration(self, seed: int) -> None:
        """The calibration start (membrane just short of the fixed object), stiff."""
        self.backend.reset_calibration(int(seed))
        self.tactile.reset()
        self.task, self.seed, self.resets = None, int(seed), self.resets + 1

    def move_to_joints(self, q: object, task: str | None = None) -> None:
        """Go to joint angles (7,) rad inside the joint limits (e.g. a raw demo's start)."""
        target = self.limits.check_joints(q)
        self.backend.move_to_joints(target, task=task)
        self.tactile.reset()
        if task is not None:
            self.task, self.seed = task, None
        self.resets += 1

    # ------------------------------------------------------------ motion
    def set_freedrive(self, on: bool) -> None:
        if not isinstance(on, bool | np.bool_):
            raise SafetyError(f"freedrive must be true or false, got {on!r}")
        self.backend.set_freedrive(bool(on))

    def set_desired_pose(self, pos: object, quat: object) -> None:
        """Move the carrot; refused outside the box or beyond one step's caps from the
        current desired pose."""
        p = self.limits.vector("pos", pos, 3, "x, y, z in m")
        q = self.limits.quaternion(quat)
        s = self.backend.state()
        self.limits.check_position(p, current=s.desired_pos)
        self.limits.check_pose_jump(p, q, s.desired_pos, s.desired_quat)
        self.backend.set_desired_pose(p, q)

    def apply_action(self, delta: object, strict: bool = False) -> np.ndarray:
        """Compose a tool-frame delta onto the desired pose; returns the delta applied.

        Over-cap deltas are scaled to the caps, or refused when ``strict`` (operator
        commands are strict); a target outside the workspace box is always refused.
        """
        a = self.limits.vector("delta", delta, 6, "dx, dy, dz in m; rx, ry, rz in rad")
        capped = self.limits.cap_action(a, strict)
        s = self.backend.state()
        self.limits.check_action_target(capped, s.desired_pos, s.desired_quat)
        applied = np.asarray(self.backend.apply_action(capped, strict=strict), float)
        self.last_action = applied
        return applied

    def set_hand_target(self, pos: object | None, quat: object | None = None) -> None:
        """Twin only: a simulated hand pulling the wrist toward ``pos`` (None lets go)."""
        if pos is None:
            self.backend.set_hand_target(None)
            return
        p = self.limits.vector("pos", pos, 3, "x, y, z in m")
        self.limits.check_position(p, "hand target")
        q = None if quat is None else self.limits.quaternion(quat)
        self.backend.set_hand_target(p, q)

    def set_sts_mode(self, mode: str) -> None:
        if mode not in STS_MODES:
            raise SafetyError(f"STS mode {mode!r} is not valid; valid: {', '.join(STS_MODES)}")
        self.backend.set_sts_mode(mode)

    def hold(self) -> None:
        """Stop motion: freedrive off (the arm holds where it is), hand let go."""
        self.backend.set_freedrive(False)
        # hardware raises NotSupportedError: there is no simulated hand to let go
        with contextlib.suppress(Exception):
            self.backend.set_hand_target(None)
