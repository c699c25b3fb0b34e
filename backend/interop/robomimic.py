"""Export a store dataset to one robomimic hdf5 file (robomimic's published layout).

Layout::

    data                      attrs: total (samples in all demos), env_args (JSON)
    data/demo_<i>             attrs: num_samples, and the episode's metadata (below)
        actions               (N, 7) float32: 6-DoF tool-frame delta (m, rotation vector
                              rad) and the mode switch (+1 tactile, -1 visual)
        rewards               (N,) float32: 1 on the last sample of a successful episode
        dones                 (N,) uint8: 1 on the last sample
        obs/<key>             (N, ...) observation before the action
        next_obs/<key>        (N, ...) observation after it
    mask/train, mask/valid    demo names (bytes), a seeded split (``valid_fraction``)

An episode of T stored steps gives N = T - 1 samples: sample k pairs step k's
observation with the command taken from it (step k+1's action and mode label) and step
k+1's observation, as training from the store does. Observation keys: ``wrist_rgb``
and ``sts_rgb`` (H, W, 3) uint8 RGB; ``tool_pose`` (7: xyz m + quaternion wxyz, robot
base frame); ``rel_pose`` (7, relative to the episode's start); ``prev_rel_poses``
(35: the 5 previous relative poses, most recent first); ``joints`` (7, rad);
``tactile_wrench`` (4: F~ = Fx, Fy, Fz, tau_z, unscaled); ``contact`` (1, 0/1);
``sts_mode`` (1, +1 tactile / -1 visual); ``mode_label`` (1, the operator's label, 0
none). ``obs`` and ``next_obs`` are HDF5 virtual datasets over one copy of the T steps
(``data/demo_<i>/steps/<key>``; images gzip-compressed), which h5py reads like any other. A demo's attrs: ``episode_id``, ``task``, ``kind``,
``outcome``, ``failure_reason``, ``calibration_id``, ``parent_id``, ``seed`` and
``episode`` (the whole episode row as JSON). ``env_args`` names the twin task but no
robomimic environment: train with rollouts off.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np

from backend import store as st
from backend.interop.episodes import EpisodeData, dataset_episodes, read_episode
from backend.interop.errors import Cancelled
from backend.interop.lerobot_export import ExportResult, Progress
from backend.interop.output import staged
from sim.contract import N_PREV_POSES, POSE_DIM

log = logging.getLogger(__name__)


def observations(ep: EpisodeData) -> dict[str, np.ndarray]:
    """Every observation key of the T steps, (T, ...)."""
    obs = {
        "tool_pose": ep.measured_pose.astype(np.float32),
        "rel_pose": ep.relative_poses(),
        "prev_rel_poses": ep.previous_relative_poses().reshape(ep.length, N_PREV_POSES * POSE_DIM),
        "joints": ep.joints.astype(np.float32),
        "tactile_wrench": ep.wrench.astype(np.float32),
        "contact": ep.contact.astype(np.float32).reshape(-1, 1),
        "sts_mode": ep.sts_mode.reshape(-1, 1),
        "mode_label": ep.mode_label.reshape(-1, 1),
    }
    for camera, frames in ep.images.items():
        obs[f"{camera}_rgb"] = frames
    return obs


def split(names: list[str], valid_fraction: float, seed: int = 0) -> tuple[list[str], list[str]]:
    """A seeded train/valid split of demo names; valid gets round(fraction * n) demos
    (at least one when the fraction is above 0 and there are two or more demos)."""
    n_valid = round(valid_fraction * len(names))
    if valid_fraction > 0 and len(names) > 1:
        n_valid = max(n_valid, 1)
    n_valid = min(n_valid, len(names) - 1) if len(names) > 1 else 0
    order = np.random.default_rng(seed).permutation(len(names))
    valid = sorted((names[i] for i in order[:n_valid]), key=lambda s: int(s.split("_")[1]))
    return [n for n in names if n not in valid], valid


def export_robomimic(
    store: st.Store,
    *,
    dataset: str,
    out: Path,
    valid_fraction: float = 0.1,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> ExportResult:
    """Write store dataset ``dataset`` to the new hdf5 file ``out``; return what was written.

    Episodes of one step (no sample) are left out. Refuses an existing ``out`` and an
    unknown dataset before writing; a failure or cancel leaves no file under ``out``.
    """
    if not 0.0 <= valid_fraction < 1.0:
        raise st.InvalidValue("valid_fraction", f"{valid_fraction} is not in [0, 1)")
    ids = dataset_episodes(store, dataset)
    ds = st.get_dataset(store, name=dataset)
    names: list[str] = []
    total = 0
    cameras: set[str] = set()
    with staged(out) as tmp, h5py.File(tmp, "w") as f:
        data = f.create_group("data")
        for e, episode_id in enumerate(ids):
            if cancelled is not None and cancelled():
                raise Cancelled(f"export cancelled after {e} of {len(ids)} episodes")
            ep = read_episode(store, episode_id)
            if ep.length < 2:
                log.info("episode %d has one step and so no sample; left out", episode_id)
                continue
            name = f"demo_{len(names)}"
            _write_demo(data.create_group(name), ep)
            cameras.update(ep.images)
            names.append(name)
            total += ep.length - 1
            if progress is not None:
                progress((e + 1) / len(ids), f"exported {e + 1}/{len(ids)} episodes")
        if not names:
            raise st.InvalidValue("dataset", f"{dataset!r} has no episode with two or more steps")
        data.attrs["total"] = total
        tasks = sorted({str(data[n].attrs["task"]) for n in names})
        data.attrs["env_args"] = json.dumps(
            {
                "env_name": "sts-studio-twin",
                "type": None,
                "env_kwargs": {"tasks": tasks, "control_freq": 10},
                "studio": {
                    "dataset": ds.name,
                    "description": ds.description,
                    "calibration_id": ds.calibration_id,
                },
            }
        )
        train, valid = split(names, valid_fraction)
        mask = f.create_group("mask")
        mask.create_dataset("train", data=np.array(train, dtype="S"))
        mask.create_dataset("valid", data=np.array(valid, dtype="S"))
    return ExportResult(Path(out).absolute(), len(names), total, tuple(sorted(cameras)))


def _write_demo(group: h5py.Group, ep: EpisodeData) -> None:
    n = ep.length - 1
    actions = ep.next_actions()[:n]
    rewards = np.zeros(n, dtype=np.float32)
    if ep.meta["outcome"] == "success":
        rewards[-1] = 1.0
    dones = np.zeros(n, dtype=np.uint8)
    dones[-1] = 1
    group.create_dataset("actions", data=actions)
    group.create_dataset("rewards", data=rewards)
    group.create_dataset("dones", data=dones)
    steps = group.create_group("steps")
    for key, values in observations(ep).items():
        # obs and next_obs are views of one (T, ...) array: steps 0..T-2 and 1..T-1
        opts = {"compression": "gzip", "compression_opts": 1, "chunks": (1, *values.shape[1:])}
        full = steps.create_dataset(key, data=values, **(opts if values.ndim == 4 else {}))
        for view, start in (("obs", 0), ("next_obs", 1)):
            layout = h5py.VirtualLayout(shape=(n, *values.shape[1:]), dtype=values.dtype)
            layout[:] = h5py.VirtualSource(".", full.name, shape=values.shape)[start : start + n]
            group.create_virtual_dataset(f"{view}/{key}", layout)
    group.attrs["num_samples"] = n
    m = ep.meta
    for key in ("task", "kind", "outcome"):
        group.attrs[key] = m[key]
    for key in ("id", "calibration_id", "parent_id", "seed"):
        group.attrs["episode_id" if key == "id" else key] = -1 if m[key] is None else int(m[key])
    group.attrs["failure_reason"] = m["failure_reason"] or ""
    group.attrs["episode"] = json.dumps(m, sort_keys=True)
