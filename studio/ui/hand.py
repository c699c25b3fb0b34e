"""The hand handle: one per browser tab, acting only for the tab that holds the lease.

On the twin the operator drags a transform handle in the 3-D view (the tool target,
base frame, m, quaternion wxyz); the twin's hand pulls the tool toward it through a
spring. Each tab gets its *own* handle in its own scene (``client.scene``), so a drag
in one browser never moves the handle another browser's teach program reads.

- In a tab that does not hold the lease the handle follows the tool; a drag there
  moves nothing: the handle snaps back to the tool, the tab is told its drag was
  refused (a notification and the Teach tab's line) and the refusal is logged.
- In the holder's tab a drag "engages" the hand: the handle stays where it was put
  (outside a program the Teach panel queues ``hand_target``; a teach program reads the
  handle every period, and while a program runs the handle never follows the tool). A
  scene reset (by anyone, seen as a new ``snapshot.resets``), a program starting or
  ending, or "Let go" puts it back on the tool, so the next drag never pulls the arm
  back to an old pose.
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

log = logging.getLogger(__name__)

FOLLOW_TOL_M = 1e-3  # a following handle is moved when the tool moved farther than this
SCALE_M = 0.18  # the gizmo's arrow length (m): big enough to grab at the default view


class HandHandle:
    """See the module docstring."""

    def __init__(self, session: UiSession) -> None:
        self.session = session
        snap = session.rig.latest
        self.handle = session.client.scene.add_transform_controls(
            "/hand_target",
            scale=SCALE_M,
            disable_rotations=True,
            position=tuple(snap.tool_pos),
            wxyz=tuple(snap.tool_quat),
        )
        self.handle.on_update(self._on_update)
        self.scale = SCALE_M
        self.engaged = False
        self.refused = 0  # drags refused in this tab
        self._placing = False  # True while the server itself moves the handle
        self._last_notice = 0.0
        self._scene: tuple[int, Any] = (snap.resets, _program_id(snap))

    @property
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The handle's pose: position (3,) m and quaternion (4,) wxyz, base frame."""
        return np.asarray(self.handle.position, float), np.asarray(self.handle.wxyz, float)

    def to_tool(self, snap: Snapshot | None = None) -> None:
        """Put the handle on the tool (and let go of it)."""
        snap = snap or self.session.rig.latest
        self.engaged = False
        self._place(snap)

    def _place(self, snap: Snapshot) -> None:
        self._placing = True
        try:
            self.handle.position = np.asarray(snap.tool_pos, float).copy()
            self.handle.wxyz = np.asarray(snap.tool_quat, float).copy()
        finally:
            self._placing = False

    def _on_update(self, event: Any) -> None:
        if self._placing or event.client is None:
            return
        s = self.session
        if not s.holds_control:
            self.refused += 1
            log.warning("refused a hand-handle drag from %s: not the lease holder", s.client_id)
            self._place(s.rig.latest)
            now = time.monotonic()
            if now - self._last_notice > 3.0:  # a drag sends many updates: tell once
                self._last_notice = now
                s.require_control("move the hand (your drag moved nothing)")
            refused = getattr(s.panels.get("teach"), "drag_refused", None)
            if refused is not None:
                refused(self.refused)
            return
        self.engaged = True
        on_drag = getattr(s.panels.get("teach"), "on_drag", None)
        if on_drag is not None:
            on_drag()

    def tick(self, snap: Snapshot) -> None:
        scene = (snap.resets, _program_id(snap))
        if scene != self._scene:  # a reset, or a program started or ended: onto the tool
            self._scene = scene
            self.engaged = False
            self._place(snap)
            return
        if self.session.holds_control and (self.engaged or snap.program is not None):
            # the holder's handle stays where it was put: a teach program reads it every
            # period (following a drifting tool would let the arm wander off on its own)
            return
        self.engaged = False
        pos = np.asarray(self.handle.position, float)
        if np.linalg.norm(pos - snap.tool_pos) > FOLLOW_TOL_M:
            self._place(snap)


def _program_id(snap: Snapshot) -> Any:
    return None if snap.program is None else snap.program.get("id")
