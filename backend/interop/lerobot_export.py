"""Export a store dataset to LeRobotDataset v3.0 (layout and features: :mod:`.lerobot_layout`).

Episodes are read one at a time; their frames go to one open mp4 per camera and their
rows to the current data file, each rolled over to the next file once it holds
``video_files_size_mb`` / ``data_files_size_mb`` (an episode never spans two files).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from backend import store as st
from backend.interop import lerobot_layout as L
from backend.interop import stats as S
from backend.interop.episodes import EpisodeData, dataset_episodes, read_episode
from backend.interop.errors import Cancelled
from backend.interop.output import staged
from backend.interop.video import Codec, VideoWriter
from backend.store import values as v
from backend.store.schema import SCHEMA_VERSION

log = logging.getLogger(__name__)

Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class ExportResult:
    path: Path
    episodes: int
    frames: int
    cameras: tuple[str, ...]


def _arrow_type(dtype: str, shape: tuple[int, ...]) -> pa.DataType:
    scalar = {
        "float32": pa.float32(),
        "float64": pa.float64(),
        "int64": pa.int64(),
        "bool": pa.bool_(),
        "string": pa.string(),
    }[dtype]
    return scalar if shape == (1,) else pa.list_(scalar, int(np.prod(shape)))


def _column(values: np.ndarray, dtype: str, shape: tuple[int, ...]) -> pa.Array:
    typ = _arrow_type(dtype, shape)
    if shape == (1,):
        return pa.array(np.asarray(values).reshape(-1), type=typ)
    flat = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
    return pa.FixedSizeListArray.from_arrays(pa.array(flat, type=typ.value_type), type=typ)


def _tasks_table(tasks: list[str]) -> pa.Table:
    """task_index with the task text as the pandas index (how LeRobot reads tasks.parquet)."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "task": tasks})
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


class _Rolling:
    """How many files of one camera's video were started, and when to start the next."""

    def __init__(self, limit_mb: float) -> None:
        self.limit = limit_mb * 1e6
        self.n = 0  # files started so far

    def index(self) -> tuple[int, int]:
        return L.chunk_file(self.n - 1)


def export_lerobot(
    store: st.Store,
    *,
    dataset: str,
    out: Path,
    codec: Codec = "av1",
    data_files_size_mb: float = L.DATA_FILES_SIZE_MB,
    video_files_size_mb: float = L.VIDEO_FILES_SIZE_MB,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> ExportResult:
    """Write store dataset ``dataset`` to the new folder ``out``; return what was written.

    Refuses an existing ``out`` (OutputExists) and an unknown dataset (NotFound listing the
    known ones) before writing anything; a failure or cancel removes the partial folder.
    """
    ids = dataset_episodes(store, dataset)
    ds = st.get_dataset(store, name=dataset)
    with staged(out) as tmp:
        result = _write(
            store, ds, ids, tmp, codec, data_files_size_mb, video_files_size_mb, progress, cancelled
        )
    return ExportResult(Path(out).absolute(), *result)


def _write(store, ds, ids, root: Path, codec, data_mb, video_mb, progress, cancelled):
    tasks: list[str] = []
    episode_rows: list[dict[str, Any]] = []
    per_feature: dict[str, list[dict[str, np.ndarray]]] = {}
    all_values: dict[str, list[np.ndarray]] = {}
    videos: dict[str, VideoWriter] = {}
    vroll: dict[str, _Rolling] = {}
    video_shape: dict[str, tuple[int, int]] = {}
    data_file = 0  # the data file being filled
    pending: list[pa.Table] = []
    pending_bytes = 0
    total = 0
    calibrations: dict[str, Any] = {}

    def flush_data() -> None:
        nonlocal pending, pending_bytes
        if pending:
            chunk, file = L.chunk_file(data_file)
            path = root / L.DATA_PATH.format(chunk_index=chunk, file_index=file)
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(pa.concat_tables(pending), path)
        pending, pending_bytes = [], 0

    try:
        for e, episode_id in enumerate(ids):
            if cancelled is not None and cancelled():
                raise Cancelled(f"export cancelled after {e} of {len(ids)} episodes")
            ep = read_episode(store, episode_id)
            if ep.meta["task"] not in tasks:
                tasks.append(ep.meta["task"])
            cal = ep.meta["calibration_id"]
            if cal is not None and str(cal) not in calibrations:
                calibrations[str(cal)] = st.get_calibration(store, calibration_id=cal).params
            row: dict[str, Any] = {
                "episode_index": e,
                "tasks": [ep.meta["task"]],
                "length": ep.length,
            }
            chunk, file = L.chunk_file(data_file)
            row["data/chunk_index"], row["data/file_index"] = chunk, file
            row["dataset_from_index"], row["dataset_to_index"] = total, total + ep.length
            table = _episode_table(ep, e, total, tasks.index(ep.meta["task"]))
            for name, feature in L.FEATURES.items():
                if feature.dtype == "string":
                    continue
                values = feature.values(ep)
                stats = S.feature_stats(values.reshape(ep.length, *feature.shape))
                per_feature.setdefault(name, []).append(stats)
                all_values.setdefault(name, []).append(values.reshape(ep.length, -1))
                for k, val in stats.items():
                    row[f"stats/{name}/{k}"] = np.asarray(val).tolist()
            pending.append(table)
            pending_bytes += table.nbytes
            if pending_bytes >= data_mb * 1e6:
                flush_data()
                data_file += 1
            # videos
            for camera in L.CAMERAS:
                frames = ep.images.get(camera)
                if frames is None:
                    if camera in video_shape:
                        raise st.InvalidValue(
                            "dataset", f"episode {episode_id} has no {camera} frames but others do"
                        )
                    continue
                key = L.video_key(camera)
                h, w = frames.shape[1:3]
                if video_shape.setdefault(camera, (h, w)) != (h, w):
                    raise st.InvalidValue(
                        "dataset",
                        f"episode {episode_id}'s {camera} frames are {w}x{h}; earlier ones were"
                        f" {video_shape[camera][1]}x{video_shape[camera][0]} (one video size per camera)",
                    )
                roll = vroll.setdefault(camera, _Rolling(video_mb))
                writer = videos.get(camera)
                if writer is None or writer.nbytes >= roll.limit:
                    if writer is not None:
                        writer.close()
                    roll.n += 1
                    c, f = roll.index()
                    writer = VideoWriter(
                        root / L.VIDEO_PATH.format(video_key=key, chunk_index=c, file_index=f),
                        fps=L.FPS,
                        width=w,
                        height=h,
                        codec=codec,
                    )
                    videos[camera] = writer
                c, f = roll.index()
                row[f"videos/{key}/chunk_index"], row[f"videos/{key}/file_index"] = c, f
                row[f"videos/{key}/from_timestamp"] = writer.frames / L.FPS
                writer.write(frames)
                row[f"videos/{key}/to_timestamp"] = writer.frames / L.FPS
                stats = S.image_stats(frames)
                per_feature.setdefault(key, []).append(stats)
                for k, val in stats.items():
                    row[f"stats/{key}/{k}"] = np.asarray(val).tolist()
            row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = 0, 0
            row.update(_studio_meta(ep))
            episode_rows.append(row)
            total += ep.length
            if progress is not None:
                progress((e + 1) / len(ids), f"exported {e + 1}/{len(ids)} episodes")
        flush_data()
    finally:
        for writer in videos.values():
            writer.close()

    (root / "meta").mkdir(parents=True, exist_ok=True)
    pq.write_table(_tasks_table(tasks), root / L.TASKS_PATH)
    ep_path = root / L.EPISODES_PATH.format(chunk_index=0, file_index=0)
    ep_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(episode_rows), ep_path)
    all_stats: dict[str, Any] = {}
    for name, per in per_feature.items():
        agg = S.aggregate(per)
        if name in all_values:  # numeric features: exact quantiles over every frame
            x = np.concatenate(all_values[name])
            exact = S.feature_stats(x)
            shape = per[0]["mean"].shape
            agg.update({q: exact[q].reshape(shape) for q in S.QUANTILES})
        all_stats[name] = S.to_json(agg)
    (root / L.STATS_PATH).write_text(json.dumps(all_stats, indent=2) + "\n")
    features: dict[str, Any] = {
        L.video_key(cam): L.video_spec(*video_shape[cam], codec)
        for cam in L.CAMERAS
        if cam in video_shape
    }
    features.update({name: L.feature_spec(name, f) for name, f in L.FEATURES.items()})
    features.update(
        {
            name: {"dtype": dtype, "shape": [1], "names": None}
            for name, dtype in L.INDEX_FEATURES.items()
        }
    )
    info = {
        "codebase_version": L.CODEBASE_VERSION,
        "robot_type": L.ROBOT_TYPE,
        "total_episodes": len(ids),
        "total_frames": total,
        "total_tasks": len(tasks),
        "chunks_size": L.CHUNKS_SIZE,
        "data_files_size_in_mb": data_mb,
        "video_files_size_in_mb": video_mb,
        "fps": L.FPS,
        "splits": {"train": f"0:{len(ids)}"},
        "data_path": L.DATA_PATH,
        "video_path": L.VIDEO_PATH if video_shape else None,
        "features": features,
        "studio": {
            "dataset": ds.name,
            "description": ds.description,
            "calibration_id": ds.calibration_id,
            "calibrations": calibrations,
            "exported_at": v.now_iso(),
            "store_schema_version": SCHEMA_VERSION,
        },
    }
    (root / L.INFO_PATH).write_text(json.dumps(info, indent=2) + "\n")
    (root / "README.md").write_text(_readme(ds.name, len(ids), total))
    log.info("exported dataset %s (%d episodes, %d frames) to LeRobot v3", ds.name, len(ids), total)
    return len(ids), total, tuple(video_shape)


def _episode_table(ep: EpisodeData, episode_index: int, first: int, task_index: int) -> pa.Table:
    n = ep.length
    cols: dict[str, pa.Array] = {}
    for name, feature in L.FEATURES.items():
        cols[name] = _column(feature.values(ep), feature.dtype, feature.shape)
    cols["timestamp"] = pa.array(np.arange(n, dtype=np.float32) / L.FPS, pa.float32())
    cols["frame_index"] = pa.array(np.arange(n), pa.int64())
    cols["episode_index"] = pa.array(np.full(n, episode_index), pa.int64())
    cols["index"] = pa.array(np.arange(first, first + n), pa.int64())
    cols["task_index"] = pa.array(np.full(n, task_index), pa.int64())
    return pa.table(cols)


def _studio_meta(ep: EpisodeData) -> dict[str, Any]:
    m = ep.meta
    return {
        "studio/episode_id": m["id"],
        "studio/kind": m["kind"],
        "studio/task": m["task"],
        "studio/outcome": m["outcome"],
        "studio/failure_reason": m["failure_reason"],
        "studio/calibration_id": m["calibration_id"],
        "studio/parent_id": m["parent_id"],
        "studio/seed": m["seed"],
        "studio/episode": json.dumps(m, sort_keys=True),
    }


def _readme(name: str, episodes: int, frames: int) -> str:
    doc = (L.__doc__ or "").strip()
    return (
        f"# {name}\n\nExported by STS Studio as LeRobotDataset v3.0: {episodes} episodes,"
        f" {frames} frames at {L.FPS} fps.\n\n{doc}\n"
    )
