"""Reading an episode's steps (signals, optionally with decoded frames) and single frames.

Frames live in their own table, keyed by (episode, step index, camera),
each with its own format and shape: cameras can be absent or added without
a migration, and a viewer scrubbing through an episode fetches one encoded
frame at a time (:func:`get_frame`). Measured against blobs inline in the
steps rows (20 episodes x 120 steps of bench frames, shared 2-core
machine): insert + commit the same (0.15 ms/step), one episode's signals
0.5 vs 0.3 ms, but a signal scan over every episode 2.0 vs 3.2 ms, because
inline blobs leave 0.5-4 kB of each image on the steps table's own pages.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from backend.store import values as v
from backend.store.database import Store
from backend.store.episodes import require_episode
from backend.store.errors import EpisodePurged, InvalidValue, NotFound
from backend.store.images import MEDIA_TYPES, decode
from backend.store.records import Frame, Step

_STEP_COLUMNS = (
    "idx, t, joints, measured_pose, desired_pose, action, sts_mode, mode_label, wrench,"
    " contact, ground_truth, sts_reference"
)


def _require_recorded(db: Any, episode_id: Any) -> dict[str, Any]:
    """The episode's row; NotFound, or EpisodePurged when its steps were purged."""
    row = require_episode(db, episode_id)
    if row["purged_at"] is not None:
        raise EpisodePurged(episode_id, row["purged_at"])
    return row


def get_steps(
    store: Store,
    *,
    episode_id: int,
    images: bool = False,
    encoded: bool = False,
    cameras: tuple[str, ...] = v.CAMERAS,
    start: int = 0,
    stop: int | None = None,
) -> list[Step]:
    """Steps ``start <= index < stop`` of an episode, in order.

    images: also load each step's frames into ``Step.images`` for the given
    ``cameras``: decoded (camera -> (H, W, 3) uint8 RGB), or with ``encoded``
    the stored PNG/JPEG bytes (for a consumer that decodes later, once).
    """
    for camera in cameras:
        v.choice("cameras", camera, v.CAMERAS)
    if start < 0 or (stop is not None and stop < start):
        raise InvalidValue("start/stop", f"need 0 <= start <= stop, got {start}, {stop}")
    db = store.db
    with db.atomic():  # one snapshot for steps and frames
        _require_recorded(db, episode_id)
        end = stop if stop is not None else 2**62
        rows = db.execute(
            f"SELECT {_STEP_COLUMNS} FROM steps WHERE episode_id = ? AND idx >= ? AND idx < ?"
            " ORDER BY idx",
            (episode_id, start, end),
        ).fetchall()
        frames: dict[int, dict[str, Any]] = {}
        if images and rows and cameras:
            marks = ",".join("?" * len(cameras))
            for idx, camera, channels, data in db.execute(
                "SELECT idx, camera, channels, data FROM frames WHERE episode_id = ?"
                f" AND idx >= ? AND idx < ? AND camera IN ({marks})",
                (episode_id, start, end, *cameras),
            ):
                frames.setdefault(idx, {})[camera] = (channels, data)
    # the frames decode in the pool while this thread parses the signals; each step's
    # images dict is filled in place once they are done
    finish = None if encoded else _decode_all(frames)
    out = []
    for r in rows:
        step_frames = frames.get(r[0], {})
        decoded: dict[str, Any]
        if encoded:
            decoded = {cam: bytes(data) for cam, (_ch, data) in step_frames.items()}
        else:
            decoded = step_frames
        out.append(
            Step(
                episode_id=episode_id,
                index=r[0],
                t=r[1],
                joints=v.from_json(r[2]),
                measured_pose=v.from_json(r[3]),
                desired_pose=v.from_json(r[4]),
                action=v.from_json(r[5]),
                sts_mode=r[6],
                mode_label=r[7],
                wrench=v.from_json(r[8]),
                contact=bool(r[9]),
                ground_truth=v.from_json(r[10]),
                sts_reference=v.read_sts_reference(r[11]),
                images=decoded,
            )
        )
    if finish is not None:
        finish()
    return out


_PARALLEL_FROM = 16  # frames; fewer decode faster than a hand-over to the pool


@functools.cache
def _decoder_pool() -> ThreadPoolExecutor:
    """Threads that decode an episode's frames side by side (OpenCV releases the GIL
    while it decodes): reading an episode or building a dataset scales with the cores."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    # a job process keeps to the threads the job runner gave it (backend.jobs.resources)
    allowed = int(os.environ.get("STS_STUDIO_JOB_THREADS", "0") or 0) or cores
    return ThreadPoolExecutor(
        max_workers=max(1, min(4, cores, allowed)), thread_name_prefix="frames"
    )


def _decode_all(frames: dict[int, dict[str, Any]]) -> Callable[[], None]:
    """Start decoding each (channels, bytes) in ``frames``; the function returned waits
    for them and replaces each by its decoded array, in place.

    The pool's threads take one share of the frames each (a run of whole steps, so
    that every share holds both cameras' frames alike), not a frame at a time: a frame
    decodes in 0.1-0.2 ms, about what handing one over costs (measured on 240 frames of
    ``bench store``: 34-38 ms a frame at a time, 28 ms in two shares, 37 ms in this
    thread alone)."""
    items = [(d, cam, ch, data) for d in frames.values() for cam, (ch, data) in d.items()]
    if len(items) < _PARALLEL_FROM:
        decoded = [decode(data, ch) for _d, _cam, ch, data in items]

        def done() -> None:
            for (d, cam, _ch, _data), arr in zip(items, decoded, strict=True):
                d[cam] = arr

        return done
    pool = _decoder_pool()
    n = pool._max_workers
    size = -(-len(items) // n)
    shares = [items[k : k + size] for k in range(0, len(items), size)]

    def work(share: list[tuple[dict[str, Any], str, int, Any]]) -> None:
        for d, cam, ch, data in share:
            d[cam] = decode(data, ch)  # each frame's own key: no two threads share one

    futures = [pool.submit(work, share) for share in shares]

    def finish() -> None:
        for f in futures:
            f.result()

    return finish


def get_frame(store: Store, *, episode_id: int, index: int, camera: str) -> Frame:
    """One encoded frame (PNG or JPEG bytes; ``media_type`` for HTTP)."""
    v.choice("camera", camera, v.CAMERAS)
    db = store.db
    row = db.execute(
        "SELECT format, height, width, channels, data FROM frames"
        " WHERE episode_id = ? AND idx = ? AND camera = ?",
        (episode_id, index, camera),
    ).fetchone()
    if row is None:
        episode = _require_recorded(db, episode_id)
        if not 0 <= index < episode["step_count"]:
            raise NotFound(
                f"step of episode {episode_id} (valid 0..{episode['step_count'] - 1})", index
            )
        raise NotFound(f"{camera} frame of episode {episode_id} step", index)
    fmt, height, width, channels, data = row
    return Frame(
        episode_id, index, camera, fmt, MEDIA_TYPES[fmt], height, width, channels, bytes(data)
    )


def frame_index(store: Store, *, episode_id: int) -> list[tuple[int, str, str]]:
    """(step index, camera, format) of every stored frame of an episode, in order."""
    _require_recorded(store.db, episode_id)
    return [
        (r[0], r[1], r[2])
        for r in store.db.execute(
            "SELECT idx, camera, format FROM frames WHERE episode_id = ? ORDER BY idx, camera",
            (episode_id,),
        )
    ]
