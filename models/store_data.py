"""Datasets from the episode store (backend.store) as training samples.

A store dataset is a named selection of episode ids. Its usable episodes (status
``complete``; episodes soft-deleted since are skipped)
are read one at a time, their frames decoded and resized into the in-memory cache of
:func:`models.dataset.build_dataset`. A stored step holds the state *after* its action (the
rig records after each control period), so actions are paired with the previous step's
observation (see :func:`step_records`). Cameras map to observation keys: ``wrist`` ->
``wrist_rgb``, ``sts`` -> ``sts_rgb``. Mode labels come from the step's ``mode_label`` (the
operator's label on replays), else its ``sts_mode``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from backend import store as st
from backend.store import datasets as store_datasets
from models.dataset import SampleDataset, build_dataset
from models.episodes import EpisodeRecord, StepRecord
from models.errors import DatasetError, TrainingCancelled
from models.observations import IMAGE_KEYS, STS_RGB, WRIST_RGB, validate_keys
from sim.contract import ACTION_DELTA_DIM, MODE_VALUE

log = logging.getLogger(__name__)

CAMERA_OF = {WRIST_RGB: "wrist", STS_RGB: "sts"}


@dataclass(frozen=True)
class StoreDatasetInfo:
    """What a store dataset is: its name, episode ids and the calibration its replays used."""

    name: str
    episode_ids: list[int]
    calibration_id: int | None


def dataset_info(store: st.Store, name: str) -> StoreDatasetInfo:
    """Look a dataset up by name (soft-deleted episodes left out).

    DatasetError naming the known datasets if there is none called ``name``.
    """
    try:
        ds = store_datasets.get_dataset(store, name=name)
    except st.NotFound:
        names = sorted(d.name for d in store_datasets.list_datasets(store))
        raise DatasetError(
            f"no dataset named {name!r} in {store.path}; known datasets: "
            f"{', '.join(names) if names else '(none yet)'}"
        ) from None
    ids = store_datasets.resolve_dataset(store, name=name, skip_deleted=True)
    return StoreDatasetInfo(ds.name, list(ids), ds.calibration_id)


def step_records(steps: list[Any]) -> list[StepRecord]:
    """Store steps -> training steps (observation, then the command issued from it).

    The rig records step k *after* control period k: its pose and images are the result of
    the action applied during period k. So the observation that action k+1 was chosen from
    is step k, and the training pair is (step k's pose and images, step k+1's action and
    mode label). The first action (chosen from the unrecorded start state) is not a
    sample, and the last step has no next action.
    """
    out = []
    for k, step in enumerate(steps):
        nxt = steps[k + 1] if k + 1 < len(steps) else None
        action = None if nxt is None or nxt.action is None else nxt.action[:ACTION_DELTA_DIM]
        label = (nxt.mode_label or nxt.sts_mode) if nxt is not None else step.sts_mode
        out.append(
            StepRecord(
                pose=np.asarray(step.measured_pose, dtype=np.float64),
                action=None if action is None else np.asarray(action, dtype=np.float32),
                mode_label=MODE_VALUE[label],
                sensor_mode=MODE_VALUE[step.sts_mode],
                wrist_rgb=step.images.get("wrist"),
                sts_rgb=step.images.get("sts"),
            )
        )
    return out


def iter_episodes(
    store: st.Store, episode_ids: list[int], observations: tuple[str, ...]
) -> Iterator[EpisodeRecord]:
    """Yield complete episodes one at a time with the frames ``observations`` need."""
    cameras = tuple(CAMERA_OF[k] for k in observations if k in IMAGE_KEYS)
    for episode_id in episode_ids:
        try:
            ep = st.get_episode(store, episode_id=episode_id)
        except st.NotFound:
            log.warning("dataset episode %s no longer exists; skipped", episode_id)
            continue
        if ep.status != "complete":
            log.info("episode %d is %s; not used for training", episode_id, ep.status)
            continue
        steps = st.get_steps(store, episode_id=episode_id, images=bool(cameras), cameras=cameras)
        yield EpisodeRecord(
            episode_id=episode_id,
            steps=step_records(steps),
            start_pose=None if ep.start_tool_pose is None else np.asarray(ep.start_tool_pose),
            info={"kind": ep.kind, "task": ep.task, "calibration_id": ep.calibration_id},
        )


def load_store_dataset(
    store: st.Store,
    name: str,
    observations: tuple[str, ...],
    image_size: tuple[int, int],
    max_episodes: int | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[SampleDataset, StoreDatasetInfo]:
    """Cache the samples of store dataset ``name``; DatasetError if none are usable.

    ``should_stop`` is asked before each episode is read; True raises TrainingCancelled
    (loading a large dataset takes a while, and a cancelled job should not wait for it).
    """
    observations = validate_keys(observations)
    info = dataset_info(store, name)
    if not info.episode_ids:
        raise DatasetError(
            f"dataset {name!r} holds no usable episodes (all deleted); make a new dataset"
        )
    data = build_dataset(
        _stoppable(iter_episodes(store, info.episode_ids, observations), should_stop),
        observations,
        image_size=image_size,
        max_episodes=max_episodes,
        name=f"dataset {name!r}",
    )
    return data, info


def _stoppable(
    episodes: Iterator[EpisodeRecord], should_stop: Callable[[], bool] | None
) -> Iterator[EpisodeRecord]:
    for ep in episodes:
        if should_stop is not None and should_stop():
            raise TrainingCancelled("cancelled while loading the dataset")
        yield ep
