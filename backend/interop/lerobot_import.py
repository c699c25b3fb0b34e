"""Import a LeRobotDataset v3.0 folder the studio exported back into store episodes.

The folder is checked before anything is written: ``meta/info.json`` with
``codebase_version`` v3.x and the ``studio.*`` features (which keep each stored step
exactly), the episodes, tasks and data parquet files it names, and a video for each
camera feature holding every episode's frames. Poses, actions, F~ and labels come back
exactly; frames come back through the video codec (lossy).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import av
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from backend import store as st
from backend.interop import lerobot_layout as L
from backend.interop.episodes import EpisodeData
from backend.interop.errors import NotTheFormat
from backend.interop.importing import (
    ImportResult,
    Incoming,
    Progress,
    read_json_object,
    store_incoming,
)
from backend.interop.video import read_range, video_info

FORMAT = "LeRobot v3.0 (studio export)"
_NEEDS = (
    "a folder with meta/info.json (codebase_version 'v3.0'), meta/tasks.parquet,"
    " meta/episodes/chunk-*/file-*.parquet, data/chunk-*/file-*.parquet and the studio.*"
    " features of an `sts-studio export --format lerobot`"
)


def _fail(path: Path, why: str) -> NotTheFormat:
    return NotTheFormat(path, FORMAT, f"{why}; expected {_NEEDS}")


def read_info(root: Path) -> dict[str, Any]:
    info = read_json_object(root, L.INFO_PATH, _fail)
    if not str(info.get("codebase_version", "")).startswith("v3."):
        raise _fail(root, f"codebase_version is {info.get('codebase_version')!r}, not v3.x")
    features = info.get("features")
    missing = [k for k in L.STUDIO_FEATURES if not isinstance(features, dict) or k not in features]
    if missing:
        raise _fail(root, f"features {missing} are missing (not a studio export)")
    return info


def _read_table(root: Path, pattern: str, what: str) -> pa.Table:
    files = sorted(root.glob(pattern))
    if not files:
        raise _fail(root, f"no {what} files ({pattern})")
    try:
        return pa.concat_tables([pq.read_table(f) for f in files], promote_options="default")
    except (pa.ArrowInvalid, OSError) as exc:
        raise _fail(root, f"{what} files cannot be read as parquet ({exc})") from None


def _col(table: pa.Table, name: str, rows: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    column = table.column(name).take(pa.array(rows))
    if shape == (1,):
        return np.asarray(column.to_numpy(zero_copy_only=False))
    flat = column.combine_chunks().flatten().to_numpy(zero_copy_only=False)
    return np.asarray(flat).reshape(len(rows), *shape)


def parse_lerobot(root: Path) -> tuple[dict[str, Any], list[Incoming]]:
    """Check the folder and describe every episode in it (frames decoded later, on load)."""
    root = Path(root).expanduser().absolute()
    info = read_info(root)
    fps = int(info.get("fps", L.FPS))
    episodes = _read_table(root, "meta/episodes/chunk-*/file-*.parquet", "episodes")
    data = _read_table(root, "data/chunk-*/file-*.parquet", "data")
    for col in ("episode_index", "length", "studio/episode", "dataset_from_index"):
        if col not in episodes.column_names:
            raise _fail(root, f"the episodes table has no {col!r} column")
    missing = [
        k
        for k in (*L.STUDIO_FEATURES, "episode_index", "frame_index")
        if k not in data.column_names
    ]
    if missing:
        raise _fail(root, f"the data files lack the columns {missing}")
    cameras = [c for c in L.CAMERAS if L.video_key(c) in info["features"]]
    frame_episode = data.column("episode_index").to_numpy()
    frame_index = data.column("frame_index").to_numpy()
    items = []
    for row in episodes.to_pylist():
        e = int(row["episode_index"])
        rows = np.flatnonzero(frame_episode == e)
        rows = rows[np.argsort(frame_index[rows], kind="stable")]
        if len(rows) != int(row["length"]):
            raise _fail(
                root, f"episode {e} has {len(rows)} frames in data/, length says {row['length']}"
            )
        videos: dict[str, tuple[Path, int, int]] = {}
        for camera in cameras:
            key = L.video_key(camera)
            path = root / L.VIDEO_PATH.format(
                video_key=key,
                chunk_index=row[f"videos/{key}/chunk_index"],
                file_index=row[f"videos/{key}/file_index"],
            )
            if not path.is_file():
                raise _fail(
                    root, f"episode {e}'s {camera} video {path.relative_to(root)} is missing"
                )
            start = round(float(row[f"videos/{key}/from_timestamp"]) * fps)
            videos[camera] = (path, start, start + len(rows))
        meta = json.loads(row["studio/episode"])
        items.append(
            Incoming(
                meta={
                    k: meta.get(k)
                    for k in (
                        "kind",
                        "task",
                        "start_tool_pose",
                        "start_joints",
                        "seed",
                        "settings",
                        "outcome",
                        "failure_reason",
                        "labels",
                        "notes",
                    )
                },
                provenance={
                    "format": "lerobot-v3",
                    "source": str(root),
                    "source_dataset": info.get("studio", {}).get("dataset"),
                    "episode_index": e,
                    "source_episode_id": meta.get("id"),
                    "source_parent_id": meta.get("parent_id"),
                    "source_calibration_id": meta.get("calibration_id"),
                    "source_policy_id": meta.get("policy_id"),
                },
                load=_loader(data, rows, videos, fps),
                source_id=meta.get("id"),
                source_parent=meta.get("parent_id"),
                source_calibration=None
                if meta.get("calibration_id") is None
                else str(meta["calibration_id"]),
                extra={"videos": videos},
            )
        )
    needed: dict[Path, int] = {}  # every video holds the frames its episodes point at
    for it in items:
        for path, _start, stop in it.extra["videos"].values():
            needed[path] = max(needed.get(path, 0), stop)
    for path, stop in needed.items():
        try:
            frames = int(video_info(path)["frames"])
        except av.error.FFmpegError as exc:
            raise _fail(root, f"{path.relative_to(root)} is not a readable video ({exc})") from None
        if frames < stop:
            raise _fail(
                root, f"{path.relative_to(root)} has {frames} frames; the episodes need {stop}"
            )
    return info, items


def _loader(
    data: pa.Table, rows: np.ndarray, videos: Mapping[str, tuple[Path, int, int]], fps: int
):
    def load() -> EpisodeData:
        f = {name: _col(data, name, rows, L.FEATURES[name].shape) for name in L.STUDIO_FEATURES}
        truth = [json.loads(g) if g else None for g in f["studio.ground_truth"]]
        images = {}
        for camera, (path, start, stop) in videos.items():
            try:
                images[camera] = read_range(path, start, stop, fps)
            except ValueError as exc:
                raise NotTheFormat(path, FORMAT, str(exc)) from None
        return EpisodeData(
            meta={},
            t=f["studio.t"].astype(np.float64),
            measured_pose=f["studio.measured_pose"],
            desired_pose=f["studio.desired_pose"],
            joints=f["studio.joints"],
            has_joints=f["studio.has_joints"].astype(bool),
            action=f["studio.action"],
            action_len=f["studio.action_len"].astype(np.int64),
            sts_mode=f["observation.sts_mode"].astype(np.float32),
            mode_label=f["mode_label"].astype(np.float32),
            wrench=f["studio.wrench"],
            has_wrench=f["studio.has_wrench"].astype(bool),
            contact=f["observation.contact"] > 0.5,
            ground_truth=truth,
            images=images,
        )

    return load


def import_lerobot(
    store: st.Store,
    *,
    path: Path,
    dataset: str | None = None,
    progress: Progress | None = None,
    cancelled=None,
) -> ImportResult:
    """Import a studio LeRobot v3.0 export as new episodes and a new dataset.

    dataset defaults to ``<exported dataset>-imported``. Calibrations the export carries
    are added as new, inactive calibrations; replays keep their raw demo when it came too.
    """
    info, items = parse_lerobot(path)
    studio = info.get("studio", {})
    name = dataset or f"{studio.get('dataset') or Path(path).name}-imported"
    return store_incoming(
        store,
        items,
        dataset=name,
        description=f"imported from LeRobot v3.0 export {Path(path).absolute()}",
        calibrations={str(k): p for k, p in (studio.get("calibrations") or {}).items()},
        calibration_note=f"imported with {Path(path).absolute()}",
        progress=progress,
        cancelled=cancelled,
    )
