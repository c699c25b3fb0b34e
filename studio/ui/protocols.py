"""What each layer of the browser UI needs of the one above it, as Protocols.

The UI is built top down: :class:`studio.ui.app.UiApp` holds the studio and creates one
:class:`studio.ui.session.Session` per browser tab, and each session holds the control
bar, the hand handle and the tab panels. Each of those is typed against the narrow
interface below rather than the class that creates it, so no module of ``studio.ui``
imports a module that imports it back (not even for type checking):

- :class:`StudioView`: what the UI uses of the studio (``backend.server.Studio``,
  started), given to ``UiApp``;
- :class:`UiHost`: what a session and its panels use of the app;
- :class:`UiSession`: what the panels, the control bar and the hand handle use of their
  tab's session;
- :class:`Panel`, :class:`Hand`: what the session and the app call on those.

This module imports nothing of ``studio.ui`` at all.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    import numpy as np
    import viser

    from backend import store as st
    from backend.rig.programs import ProgramHandle
    from backend.rig.rig import Rig
    from backend.rig.snapshot import Snapshot

#: ``launcher(store, config) -> Job``: create a job row and start its process.
JobLauncher = Callable[["st.Store", dict[str, Any]], "st.Job"]


class StudioView(Protocol):
    """The studio the UI drives: its rig and store (set once started), data folder, and
    job launchers keyed by job kind (``train``, ``evaluate``, ``export``...)."""

    @property
    def rig(self) -> Rig | None: ...

    @property
    def store(self) -> st.Store | None: ...

    @property
    def data_dir(self) -> Path: ...

    @property
    def job_launchers(self) -> Mapping[str, JobLauncher]: ...


class UiHost(Protocol):
    """The viser app as its sessions see it (:class:`studio.ui.app.UiApp`)."""

    @property
    def studio(self) -> StudioView: ...

    @property
    def rig(self) -> Rig: ...

    @property
    def store(self) -> st.Store: ...

    @property
    def data_dir(self) -> Path: ...

    @property
    def server(self) -> viser.ViserServer: ...

    @property
    def executor(self) -> Executor:
        """Where the answers of queued rig commands are handled (never the rig thread)."""
        ...

    def broadcast_refresh(self, what: str) -> None:
        """Tell every tab that ``what`` changed in the store (e.g. ``"episodes"``)."""
        ...


class Panel(Protocol):
    """A part of a tab that the UI loop updates from each snapshot (10 Hz)."""

    def tick(self, snap: Snapshot) -> None: ...


class Hand(Protocol):
    """A tab's hand handle (:class:`studio.ui.hand.HandHandle`)."""

    @property
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) m and quaternion (4,) wxyz, robot base frame."""
        ...

    def to_tool(self, snap: Snapshot | None = None) -> None: ...

    def tick(self, snap: Snapshot) -> None: ...


class UiSession(Protocol):
    """One browser tab as its panels see it (:class:`studio.ui.session.Session`)."""

    @property
    def app(self) -> UiHost: ...

    @property
    def client(self) -> viser.ClientHandle: ...

    @property
    def client_id(self) -> str:
        """The tab's label to the rig and in logs (``ui-<viser client id>``)."""
        ...

    @property
    def gui(self) -> Any:
        """The tab's ``viser.GuiApi`` (Any: viser's stubs make input handles' ``value``
        read-only and its hotkeys literals, which the panels set and pass as they may)."""
        ...

    @property
    def rig(self) -> Rig: ...

    @property
    def store(self) -> st.Store: ...

    @property
    def hand(self) -> Hand | None: ...

    @property
    def panels(self) -> Mapping[str, Panel]:
        """The tab's panels by name (``control``, ``teach``, ``review``...)."""
        ...

    @property
    def holds_control(self) -> bool: ...

    def notify(self, title: str, body: str, *, error: bool = False) -> None: ...

    def error(self, exc: BaseException | str, title: str = "Refused") -> None: ...

    def take_control(self) -> bool: ...

    def release_control(self) -> None: ...

    def require_control(self, what: str) -> bool: ...

    def discard_episode(self, episode_id: int, why: str) -> str | None: ...

    def command(
        self,
        name: str,
        *,
        title: str | None = None,
        on_done: Callable[[Any], None] | None = None,
        **kwargs: Any,
    ) -> Future | None: ...

    def run_program(
        self, fn: Callable[..., Any], *args: Any, name: str, **kwargs: Any
    ) -> ProgramHandle | None: ...
