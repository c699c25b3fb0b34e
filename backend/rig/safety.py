"""Safety limits checked before every command the rig forwards to a robot backend.

Two kinds of checks (DESIGN.md section 10):

- *Command checks* (:class:`SafetyLimits`, used by :class:`backend.rig.guarded.GuardedRobot`):
  non-finite or wrongly shaped values, a desired pose (or the pose an action would
  reach) outside the workspace box, a desired pose jumping further than one step's
  cap from the current desired pose, joint targets outside the joint limits. A refused
  command raises :class:`SafetyError` and changes nothing.
- *State monitoring* (:meth:`SafetyLimits.state_fault`): after each control period the
  measured tool position must stay inside the box (plus ``monitor_margin_m``) and the
  joints inside their limits (minus ``joint_margin_rad``); otherwise the rig faults.

The workspace box (world frame of the robot base, m) bounds the *tool* position (the STS
membrane). The default box holds the twin's four task start poses (z 0.44..0.67 m), the
handles' arcs as the doors swing open toward the robot, the calibration start and the
seed pose (0.46, 0, 0.385); it ends just above the table top (z 0.33 m), 10 cm above
the cabinet top (z 0.79 m) and short of the cabinet back wall (x 1.08 m); the cabinet
front is at x 0.78 m, its doors' hinges at y -0.55 m::

    x  0.25 .. 0.85    y  -0.65 .. 0.30    z  0.34 .. 0.85
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from backend.rig.errors import SafetyError
from sim.contract import MAX_STEP_ROT_RAD, MAX_STEP_TRANS_M, cap_tool_delta
from sim.transforms import compose_tool_delta, quat_error_local

#: Franka Panda joint limits (rad), also the twin's.
PANDA_JOINT_LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_JOINT_UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)


@dataclass(frozen=True)
class SafetyLimits:
    """Workspace box, joint limits and per-step caps. Lengths in m, angles in rad."""

    box_lower: tuple[float, float, float] = (0.25, -0.65, 0.34)
    box_upper: tuple[float, float, float] = (0.85, 0.30, 0.85)
    joint_lower: tuple[float, ...] = PANDA_JOINT_LOWER
    joint_upper: tuple[float, ...] = PANDA_JOINT_UPPER
    #: targets must keep this far from a joint limit; the monitor faults inside it
    joint_margin_rad: float = 0.005
    #: cap on an action's translation and a desired pose's jump per command (m)
    max_step_trans: float = MAX_STEP_TRANS_M
    #: cap on an action's rotation and a desired pose's turn per command (rad)
    max_step_rot: float = MAX_STEP_ROT_RAD
    #: the measured tool may overshoot the box by this much before the rig faults
    monitor_margin_m: float = 0.02
    #: tolerated |norm - 1| of a commanded quaternion
    quat_norm_tol: float = 1e-3

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.box_lower, float), np.asarray(self.box_upper, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
            raise ValueError(f"workspace box needs lower < upper on x, y, z; got {lo}, {hi}")
        if len(self.joint_lower) != len(self.joint_upper):
            raise ValueError("joint_lower and joint_upper need the same length")

    def describe_box(self) -> str:
        lo, hi = self.box_lower, self.box_upper
        return ", ".join(f"{a} {lo[i]:.2f}..{hi[i]:.2f} m" for i, a in enumerate("xyz"))

    # ------------------------------------------------------------ inputs
    @staticmethod
    def vector(name: str, value: object, n: int, what: str) -> np.ndarray:
        """``value`` as a finite float (n,) array, or SafetyError naming what is expected."""
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise SafetyError(f"{name} must be {n} numbers ({what})") from None
        if a.shape != (n,):
            raise SafetyError(f"{name} must be {n} numbers ({what}), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise SafetyError(f"{name} has non-finite values {a.tolist()}; the arm holds")
        return a

    def quaternion(self, value: object) -> np.ndarray:
        q = self.vector("quat", value, 4, "unit quaternion w, x, y, z")
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > self.quat_norm_tol:
            raise SafetyError(f"quat must have unit norm (w, x, y, z), got norm {norm:.4f}")
        return q / norm

    # ------------------------------------------------------------ command checks
    def box_distance(self, pos: np.ndarray) -> float:
        """How far (m) ``pos`` is outside the workspace box (0 inside)."""
        lo, hi = np.asarray(self.box_lower), np.asarray(self.box_upper)
        return float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - pos, pos - hi))))

    def check_position(
        self, pos: np.ndarray, what: str = "desired position", current: np.ndarray | None = None
    ) -> None:
        """Refuse ``pos`` outside the box, unless it is closer to the box than ``current``
        (the present desired position): after a fault outside, moves back are allowed."""
        outside = self.box_distance(pos)
        if outside > 0.0:
            if current is not None and outside < self.box_distance(current) - 1e-9:
                return
            raise SafetyError(
                f"{what} {np.round(pos, 4).tolist()} m is outside the workspace box "
                f"({self.describe_box()}); the arm holds"
            )

    def check_pose_jump(
        self, pos: np.ndarray, quat: np.ndarray, cur_pos: np.ndarray, cur_quat: np.ndarray
    ) -> None:
        """Refuse a desired pose further than one step's caps from the current desired pose."""
        dist = float(np.linalg.norm(pos - cur_pos))
        if dist > self.max_step_trans + 1e-9:
            raise SafetyError(
                f"desired pose is {dist:.4f} m from the current desired pose; at most "
                f"{self.max_step_trans} m per command (send intermediate poses)"
            )
        turn = float(np.linalg.norm(quat_error_local(quat, cur_quat)))
        if turn > self.max_step_rot + 1e-9:
            raise SafetyError(
                f"desired pose turns {turn:.4f} rad from the current desired orientation; at "
                f"most {self.max_step_rot} rad per command"
            )

    def cap_action(self, delta: np.ndarray, strict: bool) -> np.ndarray:
        """Cap a tool-frame delta (6,) to the per-step caps: scaled down, or refused when strict."""
        out, over = cap_tool_delta(delta, self.max_step_trans, self.max_step_rot)
        if over is not None and strict:
            raise SafetyError(
                f"action {over.part} of {over.norm:.4f} {over.unit} exceeds the per-step cap "
                f"of {over.cap} {over.unit}; the arm holds"
            )
        return out

    def check_action_target(
        self, delta: np.ndarray, cur_pos: np.ndarray, cur_quat: np.ndarray
    ) -> None:
        pos, _ = compose_tool_delta(cur_pos, cur_quat, delta)
        self.check_position(pos, "the action's target position", current=cur_pos)

    def check_joints(self, q: object) -> np.ndarray:
        n = len(self.joint_lower)
        a = self.vector("q", q, n, "joint angles in rad")
        lo = np.asarray(self.joint_lower) + self.joint_margin_rad
        hi = np.asarray(self.joint_upper) - self.joint_margin_rad
        bad = [i for i in range(n) if not lo[i] <= a[i] <= hi[i]]
        if bad:
            i = bad[0]
            raise SafetyError(
                f"joint {i + 1} target {a[i]:.4f} rad is outside its limits "
                f"{self.joint_lower[i]:.4f}..{self.joint_upper[i]:.4f} rad"
            )
        return a

    # ------------------------------------------------------------ monitoring
    def state_fault(self, tool_pos: np.ndarray, q: np.ndarray, *, check_box: bool) -> str | None:
        """Why the measured state is unsafe (a fault reason), or None."""
        if not (np.all(np.isfinite(tool_pos)) and np.all(np.isfinite(q))):
            return "the measured state has non-finite values"
        if check_box:
            lo = np.asarray(self.box_lower) - self.monitor_margin_m
            hi = np.asarray(self.box_upper) + self.monitor_margin_m
            if np.any(tool_pos < lo) or np.any(tool_pos > hi):
                return (
                    f"the tool at {np.round(tool_pos, 3).tolist()} m left the workspace box "
                    f"({self.describe_box()})"
                )
        if len(q) == len(self.joint_lower):
            lo_q = np.asarray(self.joint_lower) + 0.5 * self.joint_margin_rad
            hi_q = np.asarray(self.joint_upper) - 0.5 * self.joint_margin_rad
            for i in range(len(q)):
                if not lo_q[i] <= q[i] <= hi_q[i]:
                    return f"joint {i + 1} at {q[i]:.4f} rad reached its limit"
        return None

    def inside_box(self, tool_pos: np.ndarray) -> bool:
        return bool(
            np.all(tool_pos >= np.asarray(self.box_lower))
            and np.all(tool_pos <= np.asarray(self.box_upper))
        )
