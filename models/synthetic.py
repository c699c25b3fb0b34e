"""Synthetic episodes for tests and benchmarks (no simulator needed).

Each episode moves the tool along a straight line from a random start; the action is the next
step's offset in the tool frame (orientation fixed, so it is the position offset rotated into
the start frame), the mode switches from visual (-1) to tactile (+1) halfway, the wrist image
shows a bright square whose position follows the tool, and the STS image shows a dot grid
that shifts once in contact. Seeded; images are (height, width, 3) uint8 RGB.
"""

from __future__ import annotations

import numpy as np

from models.episodes import EpisodeRecord, StepRecord
from sim.contract import IMAGE_HEIGHT, IMAGE_WIDTH, MODE_TACTILE, MODE_VISUAL
from sim.transforms import quat_to_mat

NOMINAL = np.array([0.5, 0.0, 0.4])  # m, world
DRIFT = np.array([0.01, 0.0, 0.0])  # m per step, world


def _wrist(width: int, height: int, u: float, v: float, rng: np.random.Generator) -> np.ndarray:
    img = rng.integers(30, 60, size=(height, width, 3), dtype=np.uint8)
    s = max(2, width // 16)
    x = int(np.clip(u, 0, 1) * (width - s))
    y = int(np.clip(v, 0, 1) * (height - s))
    img[y : y + s, x : x + s] = (250, 220, 40)
    return img


def _sts(width: int, height: int, shift: int, tactile: bool) -> np.ndarray:
    img = np.full((height, width, 3), (20, 40, 120) if tactile else (60, 60, 60), dtype=np.uint8)
    pitch = max(4, width // 20)
    img[shift % pitch :: pitch, shift % pitch :: pitch] = (80, 255, 255)
    return img


def make_episodes(
    n_episodes: int = 4,
    steps: int = 20,
    width: int = IMAGE_WIDTH,
    height: int = IMAGE_HEIGHT,
    seed: int = 0,
    mode_switching: bool = True,
) -> list[EpisodeRecord]:
    """``n_episodes`` synthetic episodes of ``steps`` steps each (see the module docstring)."""
    rng = np.random.default_rng(seed)
    episodes = []
    for e in range(n_episodes):
        start = np.concatenate([rng.uniform(-0.015, 0.015, 3) + NOMINAL, (1, 0, 0, 0)])
        angle = rng.uniform(-0.15, 0.15)
        start[3:] = (np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2))
        velocity = rng.uniform(-0.01, 0.01, 3) + DRIFT
        rot = quat_to_mat(start[3:])
        poses = [start.copy() for _ in range(steps)]
        for t in range(steps):
            poses[t][:3] = start[:3] + t * velocity
        recs = []
        for t in range(steps):
            tactile = t >= steps // 2
            action = None if t == steps - 1 else np.concatenate([rot.T @ velocity, np.zeros(3)])
            frac = t / max(steps - 1, 1)
            recs.append(
                StepRecord(
                    pose=poses[t],
                    action=action,
                    mode_label=MODE_TACTILE if (tactile or not mode_switching) else MODE_VISUAL,
                    wrist_rgb=_wrist(width, height, frac, 0.5 + 20 * velocity[1], rng),
                    sts_rgb=_sts(width, height, t if tactile else 0, tactile),
                )
            )
        episodes.append(EpisodeRecord(episode_id=e, steps=recs, start_pose=start))
    return episodes
