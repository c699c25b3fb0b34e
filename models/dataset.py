"""Episodes -> cached (observation, action) samples for behaviour cloning.

A sample is one step with a command: observation from the step's images and poses, target
= the step's commanded tool-frame delta (6,) and, when the dataset switches modes, its mode
label (+1 tactile / -1 visual) as a 7th value. Images are decoded, resized and kept in
memory as uint8 tensors, so a batch is an index gather and the loader never starves the model.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import torch

from models.episodes import EpisodeRecord, decode_image, resize_image
from models.errors import DatasetError
from models.observations import IMAGE_KEYS, PREV_REL_POSES, REL_POSE, validate_keys
from sim.contract import ACTION_DELTA_DIM, IMAGE_HEIGHT, IMAGE_WIDTH, MODE_TACTILE, MODE_VISUAL
from sim.transforms import previous_poses, relative_pose

log = logging.getLogger(__name__)


@dataclass
class SampleDataset:
    """All samples of a dataset in memory.

    images: key -> (N, 3, H, W) uint8; rel_pose (N, 7); prev_rel_poses (N, 5, 7);
    targets (N, 6 or 7) float32; episode_of (N,) index into ``episode_ids``.
    """

    observations: tuple[str, ...]
    images: dict[str, torch.Tensor]
    rel_pose: torch.Tensor
    prev_rel_poses: torch.Tensor
    targets: torch.Tensor
    episode_of: torch.Tensor
    episode_ids: list
    has_mode: bool
    fixed_mode: float | None

    def __len__(self) -> int:
        return int(self.targets.shape[0])

    def batch(self, index: torch.Tensor) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """(observation dict, (B, n) targets) for a (B,) int64 index tensor."""
        obs: dict[str, torch.Tensor] = {}
        for key in self.observations:
            if key in IMAGE_KEYS:
                obs[key] = self.images[key].index_select(0, index)
            elif key == REL_POSE:
                obs[key] = self.rel_pose.index_select(0, index)
            elif key == PREV_REL_POSES:
                obs[key] = self.prev_rel_poses.index_select(0, index)
        return obs, self.targets.index_select(0, index)

    def to(self, device: torch.device) -> SampleDataset:
        """The same samples on ``device`` (a GPU holds the whole uint8 cache; no copy on CPU)."""
        if self.targets.device == device:
            return self
        return replace(
            self,
            images={k: v.to(device) for k, v in self.images.items()},
            rel_pose=self.rel_pose.to(device),
            prev_rel_poses=self.prev_rel_poses.to(device),
            targets=self.targets.to(device),
            episode_of=self.episode_of.to(device),
        )

    def nbytes(self) -> int:
        return sum(t.numel() * t.element_size() for t in self.images.values())


def _usable(ep: EpisodeRecord, image_keys: list[str]) -> str | None:
    """Why an episode cannot be used, or None if it can."""
    if not ep.steps:
        return "no steps"
    if not any(s.action is not None for s in ep.steps):
        return "no commanded actions"
    for key in image_keys:
        if any(getattr(s, key) is None for s in ep.steps if s.action is not None):
            return f"steps without {key} images"
    return None


def build_dataset(
    episodes: Iterable[EpisodeRecord],
    observations: Sequence[str],
    image_size: tuple[int, int] = (IMAGE_WIDTH, IMAGE_HEIGHT),
    max_episodes: int | None = None,
    has_mode: bool | None = None,
    name: str = "dataset",
) -> SampleDataset:
    """Cache the samples of the first ``max_episodes`` usable episodes (all if None).

    episodes: any iterable (a generator reading one episode at a time keeps memory low).
    image_size: (width, height) the encoders see. has_mode: predict the mode (7 outputs);
    None decides from the data: True when the sensor modes (or, where those are unknown,
    the mode labels) are not all the same.
    Raises DatasetError when no episode is usable, saying why each was skipped.
    """
    observations = validate_keys(observations)
    image_keys = [k for k in observations if k in IMAGE_KEYS]
    width, height = image_size
    episode_ids: list = []
    skipped: list[str] = []
    images: dict[str, list[np.ndarray]] = {k: [] for k in image_keys}
    rel, prev, targets, labels, sensor, episode_of = [], [], [], [], [], []
    for ep in episodes:
        if max_episodes is not None and len(episode_ids) >= max_episodes:
            break
        why = _usable(ep, image_keys)
        if why is not None:
            skipped.append(f"{ep.episode_id}: {why}")
            log.warning("%s: skipping episode %s (%s)", name, ep.episode_id, why)
            continue
        e = len(episode_ids)
        episode_ids.append(ep.episode_id)
        origin = ep.origin()
        series = np.stack([relative_pose(origin, np.asarray(s.pose)) for s in ep.steps])
        for t, step in enumerate(ep.steps):
            if step.action is None:
                continue
            action = np.asarray(step.action, dtype=np.float32).reshape(-1)[:ACTION_DELTA_DIM]
            if action.shape != (ACTION_DELTA_DIM,) or not np.all(np.isfinite(action)):
                raise DatasetError(
                    f"{name}: episode {ep.episode_id} step {t} action must be 6 finite values, "
                    f"got {action.shape}"
                )
            for key in image_keys:
                img = decode_image(getattr(step, key), f"episode {ep.episode_id} step {t} {key}")
                images[key].append(resize_image(img, width, height))
            rel.append(series[t])
            prev.append(previous_poses(series, t))
            targets.append(action)
            labels.append(MODE_TACTILE if step.mode_label > 0 else MODE_VISUAL)
            sensor.append(step.sensor_mode)
            episode_of.append(e)
    if not episode_ids:
        detail = "; ".join(skipped[:5]) if skipped else "it holds no episodes"
        raise DatasetError(
            f"{name} has no usable episodes for observations {list(observations)} ({detail})"
        )
    label_arr = np.asarray(labels, dtype=np.float32)
    known = all(m is not None for m in sensor)
    modes = np.asarray(sensor, dtype=np.float32) if known else label_arr
    switching = bool(len(np.unique(modes)) > 1) if has_mode is None else has_mode
    target_arr = np.stack(targets)
    if switching:
        target_arr = np.concatenate([target_arr, label_arr[:, None]], axis=1)
    ds = SampleDataset(
        observations=observations,
        images={
            k: torch.from_numpy(np.stack(v)).permute(0, 3, 1, 2).contiguous()
            for k, v in images.items()
        },
        rel_pose=torch.from_numpy(np.stack(rel)),
        prev_rel_poses=torch.from_numpy(np.stack(prev)),
        targets=torch.from_numpy(target_arr.astype(np.float32)),
        episode_of=torch.tensor(episode_of, dtype=torch.int64),
        episode_ids=episode_ids,
        has_mode=switching,
        fixed_mode=None if switching else (1.0 if modes[0] > 0 else -1.0),
    )
    log.info(
        "%s: %d samples from %d episodes (%d skipped), images %.1f MB, mode output %s",
        name,
        len(ds),
        len(episode_ids),
        len(skipped),
        ds.nbytes() / 1e6,
        switching,
    )
    return ds
