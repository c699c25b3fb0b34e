"""Write tactile-il demonstration folders (the authors' layout, as the issue describes it)
from twin-recorded episodes, and pickles that are not plain data."""

from __future__ import annotations

import gzip
import json
import os
import pickle
from pathlib import Path

import numpy as np

from backend import store as st
from sim.transforms import previous_poses, relative_pose_series, tool_delta_between


def xyzw(pose: list[float]) -> np.ndarray:
    return np.array([*pose[:3], pose[4], pose[5], pose[6], pose[3]])


def transitions(store: st.Store, episode_id: int) -> list[tuple[dict, np.ndarray, dict]]:
    """(observation, action, next observation) per step pair; actions are the tool deltas
    between the poses, the mode switch +1 once the operator's label says tactile."""
    steps = st.get_steps(store, episode_id=episode_id, images=True)
    poses = np.array([s.measured_pose for s in steps])
    rel = relative_pose_series(poses)
    obs = [
        {
            "pose": xyzw(s.measured_pose),
            "prev_pose": previous_poses(rel, k),
            "joint_pos": np.array(s.joints),
            "wrist_rgb": s.images["wrist"],
            "sts_raw_image": s.images["sts"],
        }
        for k, s in enumerate(steps)
    ]
    out = []
    for k in range(len(steps) - 1):
        a, b = poses[k], poses[k + 1]
        delta = tool_delta_between(a[:3], a[3:], b[:3], b[3:])
        mode = 1.0 if steps[k + 1].mode_label == "tactile" else 0.0
        out.append((obs[k], np.array([*delta, mode]), obs[k + 1]))
    return out


def write_folder(root: Path, episodes: list[list], params: dict | None = None) -> Path:
    """episode 0 as a plain pickle, the others gzipped, beside dataset_parameters.json."""
    root.mkdir(parents=True)
    (root / "dataset_parameters.json").write_text(
        json.dumps(params or {"task": "GlassKnobOpen", "control_freq": 10, "sts_mode": "switch"})
    )
    for i, ep in enumerate(episodes):
        data = pickle.dumps(ep, protocol=4)
        if i == 0:
            (root / f"{i:03d}.pkl").write_bytes(data)
        else:
            (root / f"{i:03d}.pkl.gz").write_bytes(gzip.compress(data))
    return root


class RunsCode:
    """Unpickling this would run a shell command (what a hostile pickle does)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))
