"""The rig's per-step recorder: one episode at a time, one store step per control period.

While an episode is open, the rig appends one step after every control period (after
the backend stepped and the snapshot was built): time since the episode began (s,
robot clock), measured and desired tool pose (7,) ``[x, y, z, qw, qx, qy, qz]``,
joints (7,) rad, the action applied in that period (6,) (the capped delta, None when
no action was sent), STS mode and the period's mode label, F~ (4,) (tactile mode),
the contact flag, the twin's ground truth, and the wrist and STS images. Each step is
its own commit (backend.store), so a crash loses at most the open episode, which the
store marks aborted when it is next opened.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from backend import store as st
from backend.rig.errors import RecordingError
from backend.rig.robot import RobotState
from backend.rig.snapshot import Snapshot, to_jsonable
from backend.rig.tactile import FrameRestart

log = logging.getLogger(__name__)


@dataclass
class OpenEpisode:
    id: int
    kind: str
    task: str
    owner: str  # client id or program name that began it
    t0: float | None = None  # robot time of the first recorded period
    last_t: float = -1.0
    steps: int = 0
    sts_referenced: bool = False  # a tactile step has recorded its STS reference

    def to_dict(self) -> dict[str, Any]:
        return {
            "episode_id": self.id,
            "kind": self.kind,
            "task": self.task,
            "owner": self.owner,
            "steps": self.steps,
        }


def pose7(pos: np.ndarray, quat: np.ndarray) -> list[float]:
    return [float(x) for x in (*pos, *quat)]


class Recorder:
    """Begin/record/finish/abort against one store. Rig thread only."""

    def __init__(
        self,
        store: st.Store | None,
        period_s: float,
        sts_sensor: Callable[[], str | None] = lambda: None,
    ) -> None:
        """sts_sensor: the simulated STS optics the frames are drawn with (the backend's
        :meth:`~backend.rig.robot.RobotBackend.sts_sensor`; None for a physical one)."""
        self.store = store
        self.period_s = period_s
        self.sts_sensor = sts_sensor
        self.open: OpenEpisode | None = None
        self.last_aborted: OpenEpisode | None = None  # the episode abort() ended last
        #: (episode id, reason) of the last abort, until the next begin: what a program
        #: that still reaches for its recording is told
        self._aborted_why: tuple[int, str] | None = None

    def _store(self) -> st.Store:
        if self.store is None:
            raise RecordingError("this rig has no episode store; start it with a data folder")
        return self.store

    def begin(
        self, *, owner: str, state: RobotState | None = None, **begin_kwargs: Any
    ) -> st.Episode:
        """``backend.store.begin_episode`` keywords (kind, task, seed, settings, ...);
        start_joints and start_tool_pose default to ``state``'s (the arm now); the
        settings name the simulated STS optics (``sts_optics``), whoever starts the
        episode: a policy trained on two sensors' frames would see two sensors."""
        if self.open is not None:
            raise RecordingError(
                f"episode {self.open.id} is already recording (begun by {self.open.owner!r}); "
                "finish or abort it first"
            )
        if state is not None:
            if begin_kwargs.get("start_joints") is None and len(state.q) == 7:
                begin_kwargs["start_joints"] = np.asarray(state.q, float).tolist()
            if begin_kwargs.get("start_tool_pose") is None:
                begin_kwargs["start_tool_pose"] = pose7(state.tool_pos, state.tool_quat)
        sensor = self.sts_sensor()
        if sensor is not None:
            settings = dict(begin_kwargs.get("settings") or {})
            settings.setdefault("sts_optics", sensor)
            begin_kwargs["settings"] = settings
        ep = st.begin_episode(self._store(), **begin_kwargs)
        self.open = OpenEpisode(ep.id, ep.kind, ep.task, owner)
        self._aborted_why = None
        return ep

    def record(
        self,
        snap: Snapshot,
        *,
        action: np.ndarray | None,
        mode_label: str | None,
        extra_truth: dict[str, Any] | None = None,
        sts_restart: FrameRestart | None = None,
    ) -> int:
        """Append this period's step; returns its index.

        sts_restart: how this period's STS frame was processed. The episode's first
        processed frame, and any frame after a restart of the tracking, record the
        reference they were read against, so the stored frames give back the live F~.
        """
        ep = self.open
        assert ep is not None
        if ep.t0 is None:
            ep.t0 = snap.t
        t = snap.t - ep.t0
        if t < ep.last_t:  # the robot clock went back (a reset inside the episode)
            t = ep.last_t + self.period_s
        truth = None
        if snap.truth is not None or extra_truth:
            truth = to_jsonable({**(snap.truth or {}), **(extra_truth or {})})
        reference = None
        if sts_restart is not None and (sts_restart.restarted or not ep.sts_referenced):
            reference = sts_restart.markers()
        index = st.append_step(
            self._store(),
            episode_id=ep.id,
            t=t,
            measured_pose=pose7(snap.tool_pos, snap.tool_quat),
            desired_pose=pose7(snap.desired_pos, snap.desired_quat),
            joints=snap.q.tolist() if len(snap.q) == 7 else None,
            action=None if action is None else [float(x) for x in action],
            sts_mode=snap.sts_mode,
            mode_label=mode_label,
            wrench=None if snap.wrench is None else snap.wrench.tolist(),
            contact=snap.contact,
            ground_truth=truth,
            images={k: v for k, v in snap.images.items() if k in ("wrist", "sts")},
            sts_reference=reference,
        )
        ep.sts_referenced |= reference is not None
        ep.last_t = t
        ep.steps = index + 1
        return index

    def finish(self, **finish_kwargs: Any) -> st.Episode:
        """``backend.store.finish_episode`` keywords (outcome, failure_reason, labels, notes)."""
        ep = self._require_open()
        try:  # a refused outcome (InvalidValue) leaves the episode open
            return st.finish_episode(self._store(), episode_id=ep.id, **finish_kwargs)
        finally:
            if self._closed(ep.id):
                self.open = None

    def abort(self, reason: str) -> st.Episode | None:
        """Abort the open episode (kept for review); None when none was open."""
        ep = self.open
        if ep is None:
            return None
        self.open = None
        self.last_aborted = ep
        self._aborted_why = (ep.id, reason)
        try:
            out = st.abort_episode(self._store(), episode_id=ep.id, reason=reason)
        except st.StoreError as exc:  # e.g. the full disk that stopped the recording
            log.error(
                "episode %d stopped recording (%s) but could not be marked aborted: %s; "
                "the next start of the studio marks it",
                ep.id,
                reason,
                exc,
            )
            return None
        log.warning("episode %d aborted: %s", ep.id, reason)
        return out

    def _require_open(self) -> OpenEpisode:
        if self.open is None:
            if self._aborted_why is not None:
                episode_id, why = self._aborted_why
                raise RecordingError(f"episode {episode_id} is no longer recording: {why}")
            raise RecordingError("no episode is recording; begin one first")
        return self.open

    def _closed(self, episode_id: int) -> bool:
        try:
            return st.get_episode(self._store(), episode_id=episode_id).status != "recording"
        except st.StoreError:
            return True
