"""One browser tab's view of the studio: its client id, lease, notifications, commands.

Every browser tab (viser client) gets a :class:`Session`. It names the tab to the rig
(``ui-<viser client id>``, a label every browser sees), keeps the lease *token* it got
when the operator pressed "Take control" (the secret that proves control; it never
leaves the server and no other tab can present it; the UI loop renews the lease with it
every tick as the heartbeat), and turns rig commands into queued requests that carry
the token: :meth:`Session.command` only submits to the rig's queue and reports an
error as a notification when the rig answers, so a viser callback never waits on the arm.

Panels hang off the session (``session.panels``) and get :meth:`tick` calls from the UI
loop thread (10 Hz) with the latest snapshot. They know the session only as
:class:`studio.ui.protocols.UiSession`, and the session knows the app only as
:class:`studio.ui.protocols.UiHost`.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import viser

    from backend import store as st
    from backend.rig.programs import ProgramHandle
    from backend.rig.rig import Rig
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import Hand, Panel, UiHost

log = logging.getLogger(__name__)

CONFIRM_S = 10.0  # a second Discard within this many seconds confirms the first


class Session:
    """See the module docstring. Thread-safe for the calls viser callbacks make.

    ``app``: what the session needs of :class:`studio.ui.app.UiApp`; the session is what
    the panels see as :class:`studio.ui.protocols.UiSession`.
    """

    def __init__(self, app: UiHost, client: viser.ClientHandle) -> None:
        self.app = app
        self.client = client
        self.client_id = f"ui-{client.client_id}"
        self.wants_control = False
        self.token: str | None = None  # this tab's lease token while it holds control
        self.hand: Hand | None = None  # this tab's own hand handle (studio.ui.hand.HandHandle)
        self.panels: dict[str, Panel] = {}
        self._discard_pending: tuple[int, float] | None = None  # (episode, asked at)
        self._lock = threading.Lock()

    # ------------------------------------------------------------ shortcuts
    @property
    def rig(self) -> Rig:
        return self.app.rig

    @property
    def store(self) -> st.Store:
        return self.app.store

    @property
    def gui(self) -> Any:  # viser.GuiApi; see studio.ui.protocols.UiSession.gui
        return self.client.gui

    # ------------------------------------------------------------ feedback
    def notify(self, title: str, body: str, *, error: bool = False) -> None:
        """A notification in this tab only (errors in red, closed after a few seconds)."""
        try:
            self.client.add_notification(
                title,
                body,
                color="red" if error else "blue",
                auto_close_seconds=8.0 if error else 4.0,
            )
        except Exception:  # the tab may have gone away meanwhile
            log.debug("notification to %s failed", self.client_id, exc_info=True)

    def error(self, exc: BaseException | str, title: str = "Refused") -> None:
        log.info("%s: %s: %s", self.client_id, title, exc)
        self.notify(title, str(exc), error=True)

    # ------------------------------------------------------------ lease
    def take_control(self) -> bool:
        try:
            grant = self.rig.lease.acquire(self.client_id, self.token)
        except Exception as exc:
            self.error(exc, "Control not taken")
            return False
        self.token = grant.token
        self.wants_control = True
        self.notify("Control", "You hold the control lease; other browsers watch.")
        return True

    def release_control(self) -> None:
        self.wants_control = False
        token, self.token = self.token, None
        if self.rig.lease.holds(token):
            try:
                self.rig.lease.release(token)
            except Exception as exc:
                self.error(exc, "Release failed")

    @property
    def holds_control(self) -> bool:
        return self.rig.lease.holds(self.token)

    def heartbeat(self) -> None:
        """Renew the lease while this tab wants it (called by the UI loop each tick)."""
        if not self.wants_control:
            return
        if not self.rig.lease.holds(self.token):
            self.wants_control = False
            self.token = None
            self.notify("Control lost", "The control lease expired or was taken.", error=True)
            return
        try:
            self.rig.lease.renew(self.token)
        except Exception:
            self.wants_control = False

    def require_control(self, what: str) -> bool:
        """True if this tab holds the lease; otherwise a notification saying who does
        (and a log line: a refused operator command)."""
        if self.holds_control:
            return True
        holder = self.rig.lease.info().holder
        who = f"{holder!r} holds it" if holder else "nobody holds it"
        log.warning("refused %s from %s: not the lease holder (%s)", what, self.client_id, who)
        self.notify(
            "Not in control",
            f"this browser may not {what}: it does not hold the control lease ({who}); "
            "press 'Take control' first",
            error=True,
        )
        return False

    # ------------------------------------------------------------ episodes
    def discard_episode(self, episode_id: int, why: str) -> str | None:
        """Soft-delete an episode just recorded, with reason ``discarded: <why>``, once
        the operator confirmed: the first press only asks ("press Discard again"), a
        second press for the same episode within :data:`CONFIRM_S` discards. Tells every
        tab's episode lists. Returns the reason, or None (asked, refused, notified)."""
        from backend import store as st

        now = time.monotonic()
        pending, self._discard_pending = self._discard_pending, None
        if pending is None or pending[0] != episode_id or now - pending[1] > CONFIRM_S:
            self._discard_pending = (episode_id, now)
            self.notify(
                "Discard?",
                f"Press Discard again within {CONFIRM_S:.0f} s to discard episode "
                f"{episode_id} ({why}).",
            )
            return None
        reason = f"discarded: {why}"
        try:
            st.delete_episode(self.store, episode_id=episode_id, reason=reason)
        except st.StoreError as exc:
            self.error(exc, "Discard failed")
            return None
        self.app.broadcast_refresh("episodes")
        return reason

    # ------------------------------------------------------------ commands
    def command(
        self,
        name: str,
        *,
        title: str | None = None,
        on_done: Callable[[Any], None] | None = None,
        **kwargs: Any,
    ) -> Future | None:
        """Queue rig command ``name`` under this tab's id; errors become notifications."""
        try:
            fut = self.rig.submit(name, token=self.token, caller=self.client_id, **kwargs)
        except Exception as exc:
            self.error(exc, title or name)
            return None

        def done(f: Future) -> None:  # runs in the rig thread: hand over at once
            self.app.executor.submit(report, f)

        def report(f: Future) -> None:
            exc = f.exception()
            if exc is not None:
                self.error(exc, title or f"{name} refused")
            elif on_done is not None:
                try:
                    on_done(f.result())
                except Exception:
                    log.exception("after %s", name)

        fut.add_done_callback(done)
        return fut

    def run_program(
        self, fn: Callable[..., Any], *args: Any, name: str, **kwargs: Any
    ) -> ProgramHandle | None:
        """Start a rig program under this tab's lease; None (and a notification) if refused."""
        try:
            return self.rig.run_program(
                fn, *args, token=self.token, caller=self.client_id, name=name, **kwargs
            )
        except Exception as exc:
            self.error(exc, f"{name} not started")
            return None

    # ------------------------------------------------------------ ticks
    def tick(self, snap: Snapshot) -> None:
        for name, panel in list(self.panels.items()):
            try:
                panel.tick(snap)
            except Exception:
                log.exception("panel %s tick failed for %s", name, self.client_id)
