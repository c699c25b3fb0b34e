"""The viser app: shared live view and 3-D scene, one :class:`Session` per browser tab,
and the UI loop (at most 10 Hz).

Threads: viser runs its own server thread and a pool for callbacks; callbacks only queue
requests (rig commands, programs) or touch the store. :class:`UiApp` runs one loop
thread that takes the rig's latest snapshot as soon as it is published (at most one tick
per 0.1 s, at least one per 0.2 s) and updates every view in two ``server.atomic()``
blocks, sent one after the other: first the 2-D views (the live panel and each tab's
panels), then the 3-D scene (the arm and each tab's own hand handle,
:mod:`studio.ui.hand`); it also renews the lease of tabs that hold control (the deadman
heartbeat). The time the loop spends per tick (ms) is kept in :attr:`UiApp.tick_ms`
(last), :meth:`tick_stats` (mean / p95 / max over the last 300 ticks) and logged every
30 s.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.ui.session import Session

if TYPE_CHECKING:
    from backend import store as st
    from backend.rig.rig import Rig
    from studio.ui.protocols import StudioView

log = logging.getLogger(__name__)

PERIOD_S = 0.1
#: the panels of a tab, in order: (label, icon, "module:class")
PANELS: tuple[tuple[str, str, str], ...] = (
    ("Teach", "hand-finger", "studio.ui.teach:TeachPanel"),
    ("Replay", "player-play", "studio.ui.replay:ReplayPanel"),
    ("Calibrate", "adjustments", "studio.ui.calibrate:CalibratePanel"),
    ("Train", "brain", "studio.ui.train:TrainPanel"),
    ("Evaluate", "chart-bar", "studio.ui.evaluate:EvaluatePanel"),
    ("Review", "list-search", "studio.ui.review:ReviewPanel"),
    ("Experiments", "table", "studio.ui.experiments:ExperimentsPanel"),
)


def _load(spec: str) -> Any:
    import importlib

    module, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module), attr)


class UiApp:
    """See the module docstring. ``studio``: the started studio (``backend.server.Studio``;
    what the UI uses of it is :class:`studio.ui.protocols.StudioView`). Each tab's session
    sees this app as :class:`studio.ui.protocols.UiHost`."""

    def __init__(self, studio: StudioView, host: str, port: int) -> None:
        if studio.rig is None or studio.store is None:
            raise ValueError("the UI needs a started studio (its rig and store): start it first")
        self.studio = studio
        self.rig: Rig = studio.rig
        self.store: st.Store = studio.store
        self.data_dir = studio.data_dir
        self.host, self.port = host, port
        self.server: Any = None
        self.sessions: dict[int, Session] = {}
        self._sessions_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._times: deque[float] = deque(maxlen=300)
        self.tick_ms: float | None = None
        self.ticks = 0
        self._ticked_seq = -1  # the snapshot the last tick showed
        self.arm: Any = None  # ArmView, or None without the MJCF
        self.live: Any = None  # LivePanel
        #: where the answers of queued rig commands are handled (never in the rig thread)
        self.executor = ThreadPoolExecutor(max_workers=2, thread_name_prefix="ui-answers")
        # an open tab watches the cameras: the rig renders for it
        self.rig.hub.add_watcher(lambda: bool(self.sessions))

    # ------------------------------------------------------------ lifecycle
    def start(self) -> UiApp:
        import viser

        from studio.ui.arm_view import ArmView
        from studio.ui.live import LivePanel

        self.server = viser.ViserServer(host=self.host, port=self.port, verbose=False)
        self.server.gui.configure_theme(dark_mode=False, show_logo=False)
        self.server.scene.set_up_direction("+z")
        self.server.initial_camera.position = (-0.9, -1.5, 1.4)
        self.server.initial_camera.look_at = (0.45, 0.0, 0.45)
        self.live = LivePanel(self.server.gui)
        try:
            self.arm = ArmView(self.server.scene)
        except Exception:  # no MJCF (e.g. a trimmed install): frames only
            log.exception("could not build the 3-D arm; showing the tool frame only")
            self.arm = None
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self._thread = threading.Thread(target=self._loop, name="ui-loop", daemon=True)
        self._thread.start()
        log.info("browser UI on http://%s:%d", self.host, self.server.get_port())
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
        for session in list(self.sessions.values()):
            session.release_control()
        if self.server is not None:
            self.server.stop()
        self.executor.shutdown(wait=False, cancel_futures=True)

    @property
    def url(self) -> str:
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.server.get_port()}"

    # ------------------------------------------------------------ clients
    def _connect(self, client: Any) -> None:
        session = Session(self, client)
        try:
            self._build_session(session)
        except Exception:
            log.exception("building the UI for %s failed", session.client_id)
        with self._sessions_lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client: Any) -> None:
        with self._sessions_lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.release_control()

    def _build_session(self, session: Session) -> None:
        from studio.ui.control import ControlBar
        from studio.ui.hand import HandHandle

        gui = session.gui
        session.hand = HandHandle(session)  # this tab's own handle (see studio.ui.hand)
        session.panels["control"] = ControlBar(session)
        tabs = gui.add_tab_group()
        for label, icon, spec in PANELS:
            with tabs.add_tab(label, icon=_icon(icon)):
                session.panels[label.lower()] = _load(spec)(session)

    def broadcast_refresh(self, what: str) -> None:
        """Tell every tab that ``what`` changed in the store (e.g. 'episodes')."""
        for session in list(self.sessions.values()):
            for panel in list(session.panels.values()):
                refresh = getattr(panel, "on_store_changed", None)
                if refresh is not None:
                    try:
                        refresh(what)
                    except Exception:
                        log.exception("refresh of %s failed", type(panel).__name__)

    # ------------------------------------------------------------ the loop
    def _loop(self) -> None:
        last_log = time.monotonic()
        while not self._stop.is_set():
            started = time.monotonic()
            shown = self._ticked_seq
            try:
                self.tick()
            except Exception:
                log.exception("UI tick failed")
            now = time.monotonic()
            if now - last_log > 30.0 and self._times:
                last_log = now
                s = self.tick_stats()
                log.info(
                    "UI update %.1f ms mean, %.1f ms p95 per tick (%d tabs)",
                    s["mean_ms"],
                    s["p95_ms"],
                    len(self.sessions),
                )
            # at most one tick per period for new snapshots; then the next as soon as the
            # rig publishes a newer snapshot, and one period later at the latest
            # (heartbeats, job views): a fixed 10 Hz would show a snapshot up to a period
            # late (50 ms on average). A heartbeat (no new snapshot) does not hold back
            # the next snapshot: with a slowed replay (a snapshot every 400 ms at 0.25x)
            # the contact cue came up to 100 ms late when it fell just after one
            if self._ticked_seq != shown and self._stop.wait(
                max(0.0, started + PERIOD_S - time.monotonic())
            ):
                break
            self.rig.hub.wait_newer(self._ticked_seq, timeout=PERIOD_S)

    def tick(self) -> None:
        """One UI update from the latest snapshot (see the module docstring)."""
        t0 = time.perf_counter()
        snap = self.rig.hub.latest
        if snap is None:
            return
        self._ticked_seq = snap.seq  # first: a tick that fails still counts (no hot loop)
        sessions = list(self.sessions.values())
        for session in sessions:
            session.heartbeat()
        with self.server.atomic():  # the 2-D views (images, cues, text) in a window ...
            self.live.tick(snap, self.tick_ms)
            for session in sessions:
                session.tick(snap)
        # ... sent now, on its own: the browser applies a window that touches only the
        # GUI at once, but one that also moves 3-D nodes waits for its next rendered
        # frame, slow where WebGL is software (the STS contact cue took 350 ms to show
        # in headless Chromium with the 3-D update in its window, 175 ms without)
        self.server.flush()
        with self.server.atomic():
            if self.arm is not None:
                door, angle = _door(snap)
                self.arm.update(snap.q, door, angle)
                self.arm.set_frames(
                    (snap.tool_pos, snap.tool_quat), (snap.desired_pos, snap.desired_quat)
                )
            for session in sessions:
                if session.hand is not None:
                    session.hand.tick(snap)
        self.tick_ms = 1000.0 * (time.perf_counter() - t0)
        self._times.append(self.tick_ms)
        self.ticks += 1

    def tick_stats(self) -> dict[str, float]:
        """Server-side UI update time per tick over the last 300 ticks (ms)."""
        if not self._times:
            return {"ticks": 0, "mean_ms": 0.0, "p95_ms": 0.0, "max_ms": 0.0}
        a = np.asarray(self._times)
        return {
            "ticks": float(self.ticks),
            "mean_ms": float(a.mean()),
            "p95_ms": float(np.percentile(a, 95)),
            "max_ms": float(a.max()),
        }


def _door(snap: Any) -> tuple[str | None, float | None]:
    """The task's door and its angle (rad) from the twin's truth; (None, None) without a
    task (e.g. the calibration set-up): every door is then drawn closed, as the twin's
    resets leave the doors that are not the task's."""
    from sim.tasks import TASKS

    if snap.truth is None or snap.task not in TASKS:
        return None, None
    return TASKS[snap.task].door, snap.truth.get("door_angle")


def _icon(name: str) -> Any:
    import viser

    key = name.upper().replace("-", "_")
    return getattr(viser.Icon, key, None)
