"""Import the authors' tactile-il demonstration folders into store episodes.

A tactile-il folder holds ``dataset_parameters.json`` (a JSON object; ``task`` or
``env``, and ``control_freq`` in Hz if given, are used, the whole object is kept as
provenance) and one pickle per episode (``*.pkl``, ``*.pkl.gz``, ``*.pickle``, gzipped
or not; directly in the folder or one folder down, in name order). An episode pickle is
a list of transitions ``(observation, action, next_observation)``:

- an observation is a dict with the tool ``pose`` (7,): xyz in m and a unit quaternion,
  in ``quat_order`` (default ``xyzw``, the Polymetis/SciPy order; ``wxyz`` allowed),
  robot base frame; the previous poses (``prev_pose``); the joints (``joint_pos``,
  (7,) rad); the wrist image (``wrist_rgb``) and the STS image (``sts_raw_image``),
  (H, W, 3) uint8 RGB. Other names accepted for each are listed in :data:`KEYS`.
- an action is (7,): the 6-DoF tool-frame delta (m, rotation vector rad) and the mode
  switch last (> 0 tactile, otherwise visual).

Only plain data is unpickled (:mod:`.safe_pickle`). Each episode becomes a raw episode
of ``T + 1`` steps: step 0 is the first observation (no action), step ``i + 1`` the
``next_observation`` of transition ``i`` with its action (all 7 values, as given) and
its mode switch as the mode label and the STS mode, at ``t = i / control_freq``. So the
store's training pairs (observation, next action) are the folder's (observation,
action). The previous poses are not stored (the studio derives them from the poses);
F~ and the contact flag are absent (the STS frames are kept; the studio's processor can
compute F~ from them). Provenance: ``settings["imported"]`` (format, folder, file,
SHA-256, the dataset parameters) and the labels ``imported``, ``tactile-il``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from backend import store as st
from backend.interop.episodes import EpisodeData
from backend.interop.errors import NotTheFormat
from backend.interop.importing import (
    ImportResult,
    Incoming,
    Progress,
    read_json_object,
    store_incoming,
)
from backend.interop.safe_pickle import load_plain
from sim.transforms import wxyz_from_xyzw

FORMAT = "tactile-il"
PARAMETERS = "dataset_parameters.json"
PATTERNS = ("*.pkl", "*.pkl.gz", "*.pickle", "*.pickle.gz")
QuatOrder = Literal["xyzw", "wxyz"]
#: observation field -> the key names accepted for it, the first being tactile-il's
KEYS: dict[str, tuple[str, ...]] = {
    "pose": ("pose", "ee_pose", "tool_pose"),
    "prev_poses": ("prev_pose", "prev_poses"),
    "joints": ("joint_pos", "joints", "q"),
    "wrist": ("wrist_rgb", "wrist", "wrist_image"),
    "sts": ("sts_raw_image", "sts_rgb", "sts", "sts_image"),
}
_NEEDS = (
    f"a folder with {PARAMETERS} and per-episode pickles ({', '.join(PATTERNS)}), each a list"
    " of (observation, action, next_observation) with observations holding "
    + ", ".join(f"{field} ({' or '.join(names)})" for field, names in KEYS.items())
    + " and 7-value actions (6-DoF delta, mode switch last)"
)


def _fail(path: object, why: str) -> NotTheFormat:
    return NotTheFormat(path, FORMAT, f"{why}; expected {_NEEDS}")


def episode_files(root: Path) -> list[Path]:
    found: set[Path] = set()
    for pattern in PATTERNS:
        found.update(root.glob(pattern))
        found.update(root.glob(f"*/{pattern}"))
    return sorted(p for p in found if p.is_file())


def read_parameters(root: Path) -> dict[str, Any]:
    return read_json_object(root, PARAMETERS, _fail)


def _get(obs: Mapping[str, Any], field: str, where: str) -> Any:
    for key in KEYS[field]:
        if key in obs:
            return obs[key]
    raise _fail(where, f"an observation has none of {KEYS[field]} (keys: {sorted(map(str, obs))})")


def _vector(value: Any, n: int, what: str, where: str) -> np.ndarray:
    try:
        out = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise _fail(where, f"{what} is not a list of numbers") from None
    if out.shape != (n,) or not np.all(np.isfinite(out)):
        raise _fail(
            where, f"{what} has shape {out.shape} or non-finite values; expected ({n},) finite"
        )
    return out


def _image(value: Any, what: str, where: str) -> np.ndarray:
    img = np.asarray(value)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise _fail(where, f"{what} is {img.shape} {img.dtype}; expected (H, W, 3) uint8 RGB")
    return img


def _pose_wxyz(pose: np.ndarray, order: QuatOrder) -> np.ndarray:
    q = pose[3:] if order == "wxyz" else wxyz_from_xyzw(pose[3:])
    norm = float(np.linalg.norm(q))
    if not 0.99 < norm < 1.01:
        raise ValueError(f"quaternion {pose[3:].tolist()} is not unit length (norm {norm:.3g})")
    return np.concatenate([pose[:3], q])  # kept as recorded, not renormalised


def parse_episode(
    path: Path, quat_order: QuatOrder, fps: float
) -> tuple[EpisodeData, dict[str, Any]]:
    """One pickle -> arrays of T + 1 steps and the start fields (see the module docstring)."""
    where = str(path)
    transitions = load_plain(path)
    if not isinstance(transitions, list | tuple) or not transitions:
        raise _fail(where, f"the pickle holds a {type(transitions).__name__}, not a non-empty list")
    observations: list[Mapping[str, Any]] = []
    actions: list[np.ndarray] = []
    for i, tr in enumerate(transitions):
        if not isinstance(tr, list | tuple) or len(tr) != 3:
            raise _fail(
                where, f"transition {i} is not an (observation, action, next_observation) triple"
            )
        obs, act, nxt = tr
        if not isinstance(obs, Mapping) or not isinstance(nxt, Mapping):
            raise _fail(where, f"transition {i}'s observations are not dicts")
        if i == 0:
            observations.append(obs)
        observations.append(nxt)
        actions.append(_vector(act, 7, f"transition {i}'s action", where))
    n = len(observations)
    poses = np.zeros((n, 7))
    joints = np.zeros((n, 7))
    images: dict[str, list[np.ndarray]] = {"wrist": [], "sts": []}
    for k, obs in enumerate(observations):
        raw = _vector(_get(obs, "pose", where), 7, f"observation {k}'s pose", where)
        try:
            poses[k] = _pose_wxyz(raw, quat_order)
        except ValueError as exc:
            raise _fail(where, f"observation {k}: {exc} (quat_order {quat_order!r})") from None
        _get(obs, "prev_poses", where)
        joints[k] = _vector(_get(obs, "joints", where), 7, f"observation {k}'s joints", where)
        for camera in images:
            images[camera].append(
                _image(_get(obs, camera, where), f"observation {k}'s {camera} image", where)
            )
    for camera, frames in images.items():
        if len({f.shape for f in frames}) > 1:
            raise _fail(where, f"the {camera} images change size within the episode")
    act = np.zeros((n, 7))
    act[1:] = np.stack(actions)
    mode = np.where(act[:, 6] > 0, 1.0, -1.0).astype(np.float32)
    mode[0] = mode[1]  # the sensor starts in the mode the first action keeps
    label = mode.copy()
    label[0] = 0.0
    data = EpisodeData(
        meta={},
        t=np.arange(n, dtype=np.float64) / fps,
        measured_pose=poses,
        desired_pose=poses.copy(),
        joints=joints,
        has_joints=np.ones(n, dtype=bool),
        action=act,
        action_len=np.array([0] + [7] * (n - 1), dtype=np.int64),
        sts_mode=mode,
        mode_label=label,
        wrench=np.zeros((n, 4)),
        has_wrench=np.zeros(n, dtype=bool),
        contact=np.zeros(n, dtype=bool),
        ground_truth=[None] * n,
        images={camera: np.stack(frames) for camera, frames in images.items()},
    )
    start = {"start_tool_pose": poses[0].tolist(), "start_joints": joints[0].tolist()}
    return data, start


def _constant(data: EpisodeData) -> Callable[[], EpisodeData]:
    return lambda: data


def parse_tactile_il(
    root: Path, *, quat_order: QuatOrder = "xyzw", task: str | None = None
) -> tuple[dict[str, Any], list[Incoming]]:
    """Check the folder and every episode in it (parsed now: errors before any write)."""
    root = Path(root).expanduser().absolute()
    params = read_parameters(root)
    files = episode_files(root)
    if not files:
        raise _fail(root, "it holds no episode pickles")
    fps = float(params.get("control_freq") or 10.0)
    if not 0 < fps <= 1000:
        raise _fail(root, f"control_freq {fps} is not a rate in Hz")
    task_name = task or str(params.get("task") or params.get("env") or root.name)
    items = []
    for path in files:
        data, start = parse_episode(path, quat_order, fps)
        items.append(
            Incoming(
                meta={
                    "kind": "raw",
                    "task": task_name,
                    "outcome": "unknown",
                    "labels": ["tactile-il"],
                    "notes": f"imported from {path}",
                    **start,
                },
                provenance={
                    "format": FORMAT,
                    "source": str(root),
                    "file": str(path.relative_to(root)),
                    "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                    "quat_order": quat_order,
                    "transitions": data.length - 1,
                    "dataset_parameters": params,
                },
                load=_constant(data),
            )
        )
    return params, items


def import_tactile_il(
    store: st.Store,
    *,
    path: Path,
    dataset: str | None = None,
    quat_order: QuatOrder = "xyzw",
    task: str | None = None,
    progress: Progress | None = None,
    cancelled=None,
) -> ImportResult:
    """Import a tactile-il folder as raw episodes and a new dataset (default ``tactile-il-<folder>``)."""
    _params, items = parse_tactile_il(path, quat_order=quat_order, task=task)
    root = Path(path).expanduser().absolute()
    return store_incoming(
        store,
        items,
        dataset=dataset or f"tactile-il-{root.name}",
        description=f"imported from the tactile-il folder {root}",
        progress=progress,
        cancelled=cancelled,
    )
