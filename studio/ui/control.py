"""The control bar at the top of each tab: take or release the control lease, recover
from a fault, cancel the running program. One browser holds the lease; the others
watch (their motion commands are refused with a notification naming the holder).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession


class ControlBar:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        self.state = gui.add_markdown("**Watching**", order=0.0)
        self.take = gui.add_button("Take control", color="green", order=0.1)
        self.release = gui.add_button("Release control", visible=False, order=0.2)
        self.cancel = gui.add_button("Cancel program", color="orange", order=0.3, visible=False)
        self.recover = gui.add_button("Recover from fault", color="red", order=0.4, visible=False)
        self.take.on_click(lambda _: session.take_control())
        self.release.on_click(lambda _: session.release_control())
        self.cancel.on_click(lambda _: self._cancel())
        self.recover.on_click(lambda _: self._recover())
        self._last: tuple | None = None

    def _cancel(self) -> None:
        s = self.session
        if not s.require_control("cancel the program"):
            return
        handle = s.rig.program
        if handle is None:
            s.notify("Cancel", "no program is running")
            return
        handle.cancel(f"cancelled by {s.client_id}")

    def _recover(self) -> None:
        if self.session.require_control("recover the rig"):
            self.session.command("recover", title="Recover")

    def tick(self, snap: Snapshot) -> None:
        holder = (snap.lease or {}).get("holder")
        mine = self.session.holds_control  # by token: another tab's label proves nothing
        key = (mine, holder, snap.program is not None, snap.fault is not None)
        if key == self._last:
            return
        self._last = key
        if mine:
            self.state.content = f"**You hold control** (`{holder}`)"
        elif holder:
            self.state.content = f"**Watching**: control is held by `{holder}`"
        else:
            self.state.content = "**Watching**: nobody holds control"
        self.take.visible = not mine
        self.release.visible = mine
        self.cancel.visible = mine and snap.program is not None
        self.recover.visible = snap.fault is not None
