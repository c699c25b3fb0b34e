"""Recording an episode: begin, append steps (one commit each), finish or abort.

Each :func:`append_step` is its own transaction, so a crash or kill loses at
most the episode in progress; ``recovery.recover_interrupted`` (run when a
store is opened) marks such episodes ``aborted``. Images are encoded before the
write lock is taken, so readers and other writers wait as little as possible.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from backend.store import values as v
from backend.store.database import Store
from backend.store.episodes import get_episode, require_episode
from backend.store.errors import EpisodeClosed, InvalidValue, NotFound
from backend.store.images import Encoded, check_image, encode
from backend.store.procs import process_start
from backend.store.records import Episode

log = logging.getLogger(__name__)

_INSERT_STEP = (
    "INSERT INTO steps (episode_id, idx, t, joints, measured_pose, desired_pose, action,"
    " sts_mode, mode_label, wrench, contact, ground_truth, sts_reference)"
    " VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)"
)
_INSERT_FRAME = (
    "INSERT INTO frames (episode_id, idx, camera, format, height, width, channels, data)"
    " VALUES (?,?,?,?,?,?,?,?)"
)


def begin_episode(
    store: Store,
    *,
    kind: str,
    task: str,
    start_joints: Any = None,
    start_tool_pose: Any = None,
    seed: int | None = None,
    settings: Mapping[str, Any] | None = None,
    parent_id: int | None = None,
    calibration_id: int | None = None,
    policy_id: int | None = None,
    labels: Any = (),
    notes: str = "",
) -> Episode:
    """Start recording an episode (status ``recording``).

    start_joints: (7,) rad; start_tool_pose: (7,) xyz m + quaternion wxyz.
    A ``replay`` needs ``parent_id``, the raw demo it replays.
    """
    kind = v.choice("kind", kind, v.KINDS)
    task = v.text("task", task, max_len=128)
    if not task:
        raise InvalidValue("task", "must not be empty (e.g. 'FlatHandleOpen')")
    joints = v.optional_vector("start_joints", start_joints, (v.JOINTS_LEN,))
    pose = v.optional_vector("start_tool_pose", start_tool_pose, (v.POSE_LEN,))
    seed = v.optional_int("seed", seed)
    settings_json = v.json_object("settings", settings)
    label_list = v.labels(labels)
    notes = v.text("notes", notes)
    if kind == "replay" and parent_id is None:
        raise InvalidValue(
            "parent_id", "a replay needs parent_id: the id of the raw demo it replays"
        )
    pid = os.getpid()
    with store.write() as db:
        if parent_id is not None:
            parent = require_episode(db, v.optional_int("parent_id", parent_id))
            if kind == "replay" and parent["kind"] != "raw":
                raise InvalidValue(
                    "parent_id",
                    f"episode {parent_id} is a {parent['kind']} episode; a replay's "
                    "parent must be a raw demo",
                )
        _require_row(
            db, "calibrations", "calibration", v.optional_int("calibration_id", calibration_id)
        )
        _require_row(db, "models", "model", v.optional_int("policy_id", policy_id))
        cur = db.execute(
            "INSERT INTO episodes (kind, task, parent_id, start_joints, start_tool_pose, seed,"
            " settings, calibration_id, policy_id, labels, notes, created_at, recorder_pid,"
            " recorder_start) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
            (
                kind,
                task,
                parent_id,
                _j(joints),
                _j(pose),
                seed,
                settings_json,
                calibration_id,
                policy_id,
                v.to_json("labels", label_list),
                notes,
                v.now_iso(),
                pid,
                process_start(pid),
            ),
        )
        episode_id = int(cur.lastrowid or 0)
    store.recording.add(episode_id)
    log.info("episode %d: recording %s %s", episode_id, kind, task)
    return get_episode(store, episode_id=episode_id)


def _require_row(db: Any, table: str, what: str, row_id: int | None) -> None:
    if (
        row_id is not None
        and db.execute(f"SELECT 1 FROM {table} WHERE id = ?", (row_id,)).fetchone() is None
    ):
        raise NotFound(what, row_id)


def _j(value: Any) -> str | None:
    return None if value is None else v.to_json("value", value)


def append_step(
    store: Store,
    *,
    episode_id: int,
    t: float,
    measured_pose: Any,
    desired_pose: Any,
    sts_mode: str,
    action: Any = None,
    joints: Any = None,
    mode_label: str | None = None,
    wrench: Any = None,
    contact: bool = False,
    ground_truth: Mapping[str, Any] | None = None,
    images: Mapping[str, np.ndarray] | None = None,
    sts_reference: Any = None,
) -> int:
    """Append the next step to a recording episode and commit it; return its index.

    t: s since the episode began; poses (7,); action (6,) or (7,); joints
    (7,) rad; wrench F~ (4,); images: camera name (``wrist``, ``sts``) ->
    (H, W, 3) uint8 RGB. STS frames are stored losslessly as the store's
    ``sts_format``, wrist frames as its ``wrist_format``. sts_reference: where the live STS tracker restarted
    before this step's frame, the (M, 2) px reference markers it restarted from, or an
    empty (0, 2) array when it waited for a reference frame; None when it went on from
    the previous step (see :mod:`backend.sts.stream`).
    """
    row = (
        v.finite("t", t, minimum=0.0),
        _j(v.optional_vector("joints", joints, (v.JOINTS_LEN,))),
        _j(v.vector("measured_pose", measured_pose, (v.POSE_LEN,))),
        _j(v.vector("desired_pose", desired_pose, (v.POSE_LEN,))),
        _j(v.optional_vector("action", action, v.ACTION_LENS)),
        v.choice("sts_mode", sts_mode, v.STS_MODES),
        None if mode_label is None else v.choice("mode_label", mode_label, v.STS_MODES),
        _j(v.optional_vector("wrench", wrench, (v.WRENCH_LEN,))),
        1 if bool(contact) else 0,
        None if ground_truth is None else v.json_object("ground_truth", ground_truth),
        v.sts_reference("sts_reference", sts_reference),
    )
    encoded = _encode_images(store, images or {})
    with store.write() as db:
        found = db.execute(
            "SELECT status, step_count FROM episodes WHERE id = ?", (episode_id,)
        ).fetchone()
        if found is None:
            raise NotFound("episode", episode_id)
        status, index = found
        if status != "recording":
            raise EpisodeClosed(episode_id, status)
        if index > 0:
            (last_t,) = db.execute(
                "SELECT t FROM steps WHERE episode_id = ? AND idx = ?", (episode_id, index - 1)
            ).fetchone()
            if row[0] < last_t:
                raise InvalidValue("t", f"{row[0]} s is before the previous step's {last_t} s")
        db.execute(_INSERT_STEP, (episode_id, index, *row))
        for camera, e in encoded.items():
            db.execute(
                _INSERT_FRAME,
                (episode_id, index, camera, e.format, e.height, e.width, e.channels, e.data),
            )
        db.execute("UPDATE episodes SET step_count = ? WHERE id = ?", (index + 1, episode_id))
    return int(index)


def _encode_images(store: Store, images: Mapping[str, np.ndarray]) -> dict[str, Encoded]:
    out = {}
    for camera, image in images.items():
        v.choice("images camera", camera, v.CAMERAS)
        pixels = check_image(f"images[{camera!r}]", image)
        fmt = store.sts_format if camera == "sts" else store.wrist_format
        out[camera] = encode(
            pixels,
            fmt,
            jpeg_quality=store.wrist_jpeg_quality,
            png_compression=store.png_compression,
            png_min_saving=store.png_min_saving,
        )
    return out


def finish_episode(
    store: Store,
    *,
    episode_id: int,
    outcome: str = "unknown",
    failure_reason: str | None = None,
    labels: Any = None,
    notes: str | None = None,
) -> Episode:
    """Commit a recording episode (status ``complete``) with its outcome.

    failure_reason is only for ``outcome="failure"``. labels/notes, when
    given, replace those set at :func:`begin_episode`.
    """
    outcome = v.choice("outcome", outcome, v.OUTCOMES)
    if failure_reason is not None:
        failure_reason = v.text("failure_reason", failure_reason, max_len=500)
        if outcome != "failure":
            raise InvalidValue(
                "failure_reason", f"only a failure has a reason (outcome is {outcome!r})"
            )
    sets = {"status": "complete", "outcome": outcome, "failure_reason": failure_reason}
    if labels is not None:
        sets["labels"] = v.to_json("labels", v.labels(labels))
    if notes is not None:
        sets["notes"] = v.text("notes", notes)
    return _end(store, episode_id, sets)


def abort_episode(store: Store, *, episode_id: int, reason: str) -> Episode:
    """End a recording episode as ``aborted`` (a reflex, a fault, the operator): kept for review."""
    reason = v.text("reason", reason, max_len=500)
    if not reason.strip():
        raise InvalidValue("reason", "say why the episode was aborted")
    return _end(store, episode_id, {"status": "aborted", "abort_reason": reason})


def _end(store: Store, episode_id: int, sets: dict[str, Any]) -> Episode:
    sets["ended_at"] = v.now_iso()
    with store.write() as db:
        row = require_episode(db, episode_id)
        if row["status"] != "recording":
            raise EpisodeClosed(episode_id, row["status"])
        assignments = ", ".join(f"{k} = ?" for k in sets)
        db.execute(f"UPDATE episodes SET {assignments} WHERE id = ?", (*sets.values(), episode_id))
    store.recording.discard(episode_id)
    log.info("episode %d: %s", episode_id, sets["status"])
    return get_episode(store, episode_id=episode_id)
