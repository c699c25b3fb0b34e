"""Write synthetic episodes into a real store file (test helper)."""

from __future__ import annotations

from backend import store as st
from backend.store import datasets
from models.episodes import EpisodeRecord


def record_episodes(store: st.Store, episodes: list[EpisodeRecord], task: str = "FlatHandleOpen"):
    """Record synthetic episodes as the rig does; return their ids.

    A synthetic step is (observation, action taken from it); the rig records each step after
    its control period, so stored step k holds synthetic step k's action and mode label with
    synthetic step k+1's pose and images. The start observation (synthetic step 0) is not
    stored: training from the store sees synthetic steps 1 .. T-2.
    """
    ids = []
    for ep in episodes:
        row = st.begin_episode(store, kind="raw", task=task, start_tool_pose=list(ep.start_pose))
        for t, (step, after) in enumerate(zip(ep.steps[:-1], ep.steps[1:], strict=True)):
            label = "tactile" if step.mode_label > 0 else "visual"
            st.append_step(
                store,
                episode_id=row.id,
                t=0.1 * (t + 1),
                measured_pose=list(after.pose),
                desired_pose=list(after.pose),
                action=list(step.action),
                sts_mode=label,  # the commanded mode is in effect for the frames after it
                mode_label=label,
                images={"wrist": after.wrist_rgb, "sts": after.sts_rgb},
            )
        st.finish_episode(store, episode_id=row.id, outcome="success")
        ids.append(row.id)
    return ids


def without_start(episodes: list[EpisodeRecord]) -> list[EpisodeRecord]:
    """The synthetic episodes as training from the store sees them (no start observation)."""
    return [EpisodeRecord(ep.episode_id, ep.steps[1:], ep.start_pose) for ep in episodes]


def make_dataset(store: st.Store, name: str, episode_ids: list[int]) -> None:
    datasets.create_dataset(store, name=name, episode_ids=episode_ids)


def train_tiny_model(data_dir):
    """A data folder with a (barely) trained cpu-small policy on all observations, from
    two synthetic episodes; returns its model row."""
    from backend.store import models
    from models.synthetic import make_episodes
    from studio.cli import main

    with st.Store.open_in(data_dir, wrist_format="png") as s:
        make_dataset(s, "demos", record_episodes(s, make_episodes(2, 5, width=212, height=120)))
    assert main(["train", "demos", "--steps", "2", "--data", str(data_dir)]) == 0
    with st.Store.open_in(data_dir) as s:
        (model,) = models.list_models(s)
    return model
