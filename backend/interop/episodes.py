"""A store episode as arrays, the one shape every format is written from and read into.

Per step ``k`` of an episode of ``T`` steps (the store's own order and units):

==================  ===========  ====================================================
field               shape        meaning, units, frame
==================  ===========  ====================================================
``t``               (T,)         s since the episode began (robot clock)
``measured_pose``   (T, 7)       tool (STS membrane) pose after step k's control period:
                                 xyz m + unit quaternion wxyz, robot base frame
``desired_pose``    (T, 7)       the impedance controller's target ("carrot"), same units
``joints``          (T, 7)       rad; zeros where ``has_joints`` is false
``action``          (T, 7)       the command applied during period k: 6-DoF tool-frame
                                 delta (m, rotation vector rad) [+ mode output], zero
                                 padded; ``action_len`` is 0 (none sent), 6 or 7
``sts_mode``        (T,)         the mode the STS was in: +1 tactile, -1 visual
``mode_label``      (T,)         the operator's label: +1 tactile, -1 visual, 0 none
``wrench``          (T, 4)       F~ = (Fx, Fy, Fz, tau_z), unscaled marker units
                                 (tactile mode); zeros where ``has_wrench`` is false
``contact``         (T,)         the STS contact flag
``ground_truth``    T x dict     the twin's truth (contact, door angle, ...) or None
``images``          camera ->    (T, H, W, 3) uint8 RGB, cameras ``wrist`` and ``sts``
==================  ===========  ====================================================

A stored step holds the state *after* its action (the rig records after each control
period), so the command chosen from step k's observation is step k+1's action: formats
that pair an observation with the action taken from it (LeRobot, robomimic) use
:meth:`EpisodeData.next_actions`, as training does (``models.store_data``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backend import store as st
from backend.interop.errors import UnknownDataset
from backend.store import values as v
from sim.contract import (
    ACTION_DELTA_DIM,
    ACTION_DIM,
    MODE_INDEX,
    MODE_VALUE,
    N_PREV_POSES,
    POSE_DIM,
)
from sim.transforms import previous_poses, relative_pose_series

#: a stored mode value (+1 / -1) back to the mode's name; 0 (no label) is not in it
MODE_NAME = {round(value): mode for mode, value in MODE_VALUE.items()}

#: episode-row fields a format carries as per-episode metadata
META_FIELDS = (
    "id",
    "kind",
    "task",
    "parent_id",
    "start_joints",
    "start_tool_pose",
    "seed",
    "settings",
    "calibration_id",
    "policy_id",
    "outcome",
    "failure_reason",
    "labels",
    "notes",
    "created_at",
)


@dataclass
class EpisodeData:
    """One episode's steps as arrays (see the module docstring for shapes and units)."""

    meta: dict[str, Any]
    t: np.ndarray
    measured_pose: np.ndarray
    desired_pose: np.ndarray
    joints: np.ndarray
    has_joints: np.ndarray
    action: np.ndarray
    action_len: np.ndarray
    sts_mode: np.ndarray
    mode_label: np.ndarray
    wrench: np.ndarray
    has_wrench: np.ndarray
    contact: np.ndarray
    ground_truth: list[dict[str, Any] | None]
    images: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def length(self) -> int:
        return len(self.t)

    def start_pose(self) -> np.ndarray:
        """(7,) the pose relative poses refer to: the episode's start pose, else its first step's."""
        start = self.meta.get("start_tool_pose")
        return np.asarray(start if start is not None else self.measured_pose[0], dtype=np.float64)

    def relative_poses(self) -> np.ndarray:
        """(T, 7) float32 measured poses relative to the start pose (``sim.transforms.relative_pose``)."""
        return relative_pose_series(self.measured_pose, self.start_pose())

    def previous_relative_poses(self) -> np.ndarray:
        """(T, 5, 7) float32: the relative poses at steps k-1 .. k-5 (the start before step 0)."""
        rel = self.relative_poses()
        return np.stack([previous_poses(rel, k) for k in range(self.length)]).reshape(
            self.length, N_PREV_POSES, POSE_DIM
        )

    def next_actions(self) -> np.ndarray:
        """(T, 7) float32: the command chosen from step k's observation, as a policy learns it.

        Columns 0-5: step k+1's 6-DoF delta (zeros where none was sent, and at the last
        step); column 6: the mode switch, +1 tactile / -1 visual, from step k+1's label
        (else its STS mode); the last step keeps its own.
        """
        out = np.zeros((self.length, ACTION_DIM), dtype=np.float32)
        if self.length > 1:
            out[:-1, :ACTION_DELTA_DIM] = self.action[1:, :ACTION_DELTA_DIM]
        mode = np.where(self.mode_label != 0, self.mode_label, self.sts_mode)
        out[:-1, MODE_INDEX] = mode[1:]
        out[-1, MODE_INDEX] = mode[-1]
        return out


def read_episode(
    store: st.Store, episode_id: int, cameras: tuple[str, ...] = v.CAMERAS
) -> EpisodeData:
    """The episode's row and steps, frames decoded (cameras without frames are left out)."""
    ep = st.get_episode(store, episode_id=episode_id)
    steps = st.get_steps(store, episode_id=episode_id, images=True, cameras=cameras)
    if not steps:
        raise st.InvalidValue(
            "episode_ids", f"episode {episode_id} has no steps; nothing to export"
        )
    n = len(steps)
    data = EpisodeData(
        meta={k: getattr(ep, k) for k in META_FIELDS},
        t=np.array([s.t for s in steps], dtype=np.float64),
        measured_pose=np.array([s.measured_pose for s in steps], dtype=np.float64),
        desired_pose=np.array([s.desired_pose for s in steps], dtype=np.float64),
        joints=np.zeros((n, 7)),
        has_joints=np.array([s.joints is not None for s in steps]),
        action=np.zeros((n, 7)),
        action_len=np.array([len(s.action or ()) for s in steps], dtype=np.int64),
        sts_mode=np.array([MODE_VALUE[s.sts_mode] for s in steps], dtype=np.float32),
        mode_label=np.array(
            [MODE_VALUE[s.mode_label] if s.mode_label else 0.0 for s in steps], dtype=np.float32
        ),
        wrench=np.zeros((n, 4)),
        has_wrench=np.array([s.wrench is not None for s in steps]),
        contact=np.array([s.contact for s in steps], dtype=bool),
        ground_truth=[s.ground_truth for s in steps],
    )
    for k, s in enumerate(steps):
        if s.joints is not None:
            data.joints[k] = s.joints
        if s.action is not None:
            data.action[k, : len(s.action)] = s.action
        if s.wrench is not None:
            data.wrench[k] = s.wrench
    for camera in cameras:
        frames = [s.images.get(camera) for s in steps]
        if all(f is None for f in frames):
            continue
        if any(f is None for f in frames):
            missing = [k for k, f in enumerate(frames) if f is None]
            raise st.InvalidValue(
                "episode_ids",
                f"episode {episode_id} lacks {camera} frames at steps {missing[:5]}; a video needs"
                " one frame per step",
            )
        data.images[camera] = np.stack([np.asarray(f) for f in frames])
    return data


def dataset_episodes(store: st.Store, name: str) -> list[int]:
    """The usable episode ids of dataset ``name``; NotFound lists the datasets there are."""
    try:
        ids = st.resolve_dataset(store, name=name)
    except st.NotFound:
        names = sorted(d.name for d in st.list_datasets(store))
        raise UnknownDataset(name, names) from None
    if not ids:
        raise st.InvalidValue("dataset", f"{name!r} holds no usable episodes (all deleted)")
    return ids


def write_episode(
    store: st.Store, data: EpisodeData, meta: Mapping[str, Any], *, provenance: Mapping[str, Any]
) -> int:
    """Record ``data`` as a new complete episode; return its id.

    ``meta``: begin_episode fields (kind, task, parent_id, start_tool_pose, start_joints,
    seed, calibration_id, outcome, failure_reason, labels, notes, settings). The
    provenance is kept in the episode's settings under ``"imported"`` and as the label
    ``imported``. An episode that fails half-way is aborted and soft-deleted with the
    reason (the store never removes a row), and the error raised.
    """
    settings = dict(meta.get("settings") or {})
    settings["imported"] = dict(provenance)
    labels = [*list(meta.get("labels") or []), "imported"]
    ep = st.begin_episode(
        store,
        kind=meta["kind"],
        task=meta["task"],
        parent_id=meta.get("parent_id"),
        start_tool_pose=meta.get("start_tool_pose"),
        start_joints=meta.get("start_joints"),
        seed=meta.get("seed"),
        calibration_id=meta.get("calibration_id"),
        settings=settings,
        labels=labels,
        notes=meta.get("notes") or "",
    )
    try:
        for k in range(data.length):
            n_act = int(data.action_len[k])
            label = MODE_NAME.get(int(data.mode_label[k]))
            st.append_step(
                store,
                episode_id=ep.id,
                t=float(data.t[k]),
                measured_pose=data.measured_pose[k].tolist(),
                desired_pose=data.desired_pose[k].tolist(),
                joints=data.joints[k].tolist() if data.has_joints[k] else None,
                action=data.action[k, :n_act].tolist() if n_act else None,
                sts_mode=MODE_NAME[int(data.sts_mode[k])],
                mode_label=label,
                wrench=data.wrench[k].tolist() if data.has_wrench[k] else None,
                contact=bool(data.contact[k]),
                ground_truth=data.ground_truth[k],
                images={cam: frames[k] for cam, frames in data.images.items()},
            )
    except BaseException as exc:
        discard_episodes(store, [ep.id], f"import failed: {type(exc).__name__}: {exc}")
        raise
    outcome = meta.get("outcome") or "unknown"
    st.finish_episode(
        store,
        episode_id=ep.id,
        outcome=outcome,
        failure_reason=meta.get("failure_reason") if outcome == "failure" else None,
    )
    return ep.id


def discard_episodes(store: st.Store, ids: list[int], reason: str) -> None:
    """Abort (if still recording) and soft-delete episodes an import wrote before it failed."""
    reason = reason[:480]
    for episode_id in ids:
        status = st.get_episode(store, episode_id=episode_id).status
        if status == "recording":
            st.abort_episode(store, episode_id=episode_id, reason=reason)
        if status != "deleted":
            st.delete_episode(store, episode_id=episode_id, reason=reason)
