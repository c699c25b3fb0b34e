"""LeRobotDataset v3.0 as the studio writes it: paths, features, names and units.

Layout of an export folder (LeRobot's published v3.0 layout)::

    meta/info.json                      codebase_version "v3.0", fps 10, features, paths
    meta/stats.json                     per feature: min, max, mean, std, count, q01..q99
    meta/tasks.parquet                  task text (the index) -> task_index
    meta/episodes/chunk-000/file-000.parquet   one row per episode (see below)
    data/chunk-XXX/file-YYY.parquet     one row per frame, episodes one after another
    videos/observation.images.<camera>/chunk-XXX/file-YYY.mp4   episodes concatenated
    README.md                           this feature table, for someone without the studio

A frame is one stored 10 Hz step. Features (dtype, shape):

=============================  ========  =====  ============================================
``observation.images.wrist``   video     H,W,3  the wrist camera, RGB
``observation.images.sts``     video     H,W,3  the STS camera (visual or tactile mode), RGB
``observation.state``          float32   56     tool pose (xyz m, quaternion wxyz, robot
                                                base frame), the pose relative to the
                                                episode's start (same units, start frame),
                                                the 5 previous relative poses (most recent
                                                first), the 7 joint angles (rad)
``observation.tactile_wrench`` float32   4      F~ = (Fx, Fy, Fz, tau_z), the STS wrench
                                                estimate in unscaled marker units (zeros in
                                                visual mode)
``observation.contact``        float32   1      the STS contact flag, 0 or 1
``observation.sts_mode``       float32   1      the mode the STS was in: +1 tactile, -1 visual
``action``                     float32   7      the command taken from this frame: 6-DoF
                                                tool-frame delta (m, rotation vector rad)
                                                and the mode switch (+1 tactile, -1 visual);
                                                zero delta where none was commanded (raw
                                                demos) and at an episode's last frame
``mode_label``                 float32   1      the operator's mode label: +1 tactile, -1
                                                visual, 0 none
``next.done``                  bool      1      true on an episode's last frame
``timestamp`` ...              LeRobot's own: timestamp (s), frame_index, episode_index,
                                                index (global), task_index
=============================  ========  =====  ============================================

``studio.*`` features keep the stored step exactly (float64), for re-import and anyone
who wants the raw record: ``studio.t`` (s), ``studio.measured_pose`` and
``studio.desired_pose`` (7: xyz m + wxyz), ``studio.joints`` (7, rad) with
``studio.has_joints``, ``studio.action`` (7: the action applied during this period,
zero padded) with ``studio.action_len`` (0 none, 6, or 7 with the mode output),
``studio.wrench`` (4) with ``studio.has_wrench``, ``studio.ground_truth`` (the twin's
truth as JSON text, empty when none).

Episodes parquet: LeRobot's columns (episode_index, tasks, length, data/chunk_index,
data/file_index, dataset_from_index, dataset_to_index, per camera
videos/<key>/chunk_index, file_index, from_timestamp, to_timestamp,
meta/episodes/chunk_index and file_index, stats/<feature>/<stat>) and the studio's
per-episode metadata: studio/episode_id, studio/kind, studio/task, studio/outcome,
studio/failure_reason, studio/calibration_id, studio/parent_id, studio/seed and
studio/episode (the whole episode row as JSON: start pose and joints, settings, labels,
notes). ``info.json`` carries ``studio``: the dataset's name, description, calibration
id and every calibration used (params), the export time and the store schema version.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from backend.interop.episodes import EpisodeData
from backend.interop.video import CODEC_NAMES, CODECS
from sim.contract import CAMERAS as CAMERAS
from sim.contract import N_PREV_POSES, POSE_DIM

CODEBASE_VERSION = "v3.0"
FPS = 10
CHUNKS_SIZE = 1000
DATA_FILES_SIZE_MB = 100
VIDEO_FILES_SIZE_MB = 500
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
TASKS_PATH = "meta/tasks.parquet"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
ROBOT_TYPE = "franka_panda_sts"

POSE_NAMES = ["x", "y", "z", "qw", "qx", "qy", "qz"]
STATE_NAMES = (
    [f"tool.{n}" for n in POSE_NAMES]
    + [f"rel.{n}" for n in POSE_NAMES]
    + [f"prev{k}.{n}" for k in range(1, N_PREV_POSES + 1) for n in POSE_NAMES]
    + [f"joint{j}" for j in range(7)]
)
ACTION_NAMES = ["dx", "dy", "dz", "rx", "ry", "rz", "mode"]
WRENCH_NAMES = ["Fx", "Fy", "Fz", "tau_z"]


def video_key(camera: str) -> str:
    return f"observation.images.{camera}"


@dataclass(frozen=True)
class Feature:
    """One per-frame column: dtype, shape, names, and how to compute it from an episode."""

    dtype: str
    shape: tuple[int, ...]
    names: list[str] | None
    values: Callable[[EpisodeData], np.ndarray]


def _state(ep: EpisodeData) -> np.ndarray:
    prev = ep.previous_relative_poses().reshape(ep.length, N_PREV_POSES * POSE_DIM)
    return np.concatenate([ep.measured_pose, ep.relative_poses(), prev, ep.joints], axis=1).astype(
        np.float32
    )


def _done(ep: EpisodeData) -> np.ndarray:
    done = np.zeros(ep.length, dtype=bool)
    done[-1] = True
    return done


def _truth(ep: EpisodeData) -> np.ndarray:
    return np.array(["" if g is None else json.dumps(g, sort_keys=True) for g in ep.ground_truth])


#: the non-video features, in column order (LeRobot's index columns come after)
FEATURES: dict[str, Feature] = {
    "observation.state": Feature("float32", (56,), STATE_NAMES, _state),
    "observation.tactile_wrench": Feature(
        "float32", (4,), WRENCH_NAMES, lambda ep: ep.wrench.astype(np.float32)
    ),
    "observation.contact": Feature(
        "float32", (1,), ["contact"], lambda ep: ep.contact.astype(np.float32)
    ),
    "observation.sts_mode": Feature("float32", (1,), ["mode"], lambda ep: ep.sts_mode),
    "action": Feature("float32", (7,), ACTION_NAMES, EpisodeData.next_actions),
    "mode_label": Feature("float32", (1,), ["mode"], lambda ep: ep.mode_label),
    "next.done": Feature("bool", (1,), None, _done),
    "studio.t": Feature("float64", (1,), ["t"], lambda ep: ep.t),
    "studio.measured_pose": Feature("float64", (7,), POSE_NAMES, lambda ep: ep.measured_pose),
    "studio.desired_pose": Feature("float64", (7,), POSE_NAMES, lambda ep: ep.desired_pose),
    "studio.joints": Feature(
        "float64", (7,), [f"joint{j}" for j in range(7)], lambda ep: ep.joints
    ),
    "studio.has_joints": Feature("bool", (1,), None, lambda ep: ep.has_joints),
    "studio.action": Feature("float64", (7,), ACTION_NAMES, lambda ep: ep.action),
    "studio.action_len": Feature("int64", (1,), None, lambda ep: ep.action_len),
    "studio.wrench": Feature("float64", (4,), WRENCH_NAMES, lambda ep: ep.wrench),
    "studio.has_wrench": Feature("bool", (1,), None, lambda ep: ep.has_wrench),
    "studio.ground_truth": Feature("string", (1,), None, _truth),
}
INDEX_FEATURES = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
#: the features an import needs to rebuild store episodes exactly
STUDIO_FEATURES = tuple(k for k in FEATURES if k.startswith("studio.")) + (
    "observation.tactile_wrench",
    "observation.contact",
    "observation.sts_mode",
    "mode_label",
)


def feature_spec(name: str, feature: Feature) -> dict[str, object]:
    return {"dtype": feature.dtype, "shape": list(feature.shape), "names": feature.names}


def video_spec(height: int, width: int, codec: str) -> dict[str, object]:
    return {
        "dtype": "video",
        "shape": [height, width, 3],
        "names": ["height", "width", "channels"],
        "info": {
            "video.height": height,
            "video.width": width,
            "video.codec": CODEC_NAMES[codec],
            "video.pix_fmt": CODECS[codec][3],
            "video.is_depth_map": False,
            "video.fps": FPS,
            "video.channels": 3,
            "has_audio": False,
        },
    }


def chunk_file(n: int) -> tuple[int, int]:
    """The (chunk_index, file_index) of the n-th file of a kind (CHUNKS_SIZE files a chunk)."""
    return n // CHUNKS_SIZE, n % CHUNKS_SIZE
