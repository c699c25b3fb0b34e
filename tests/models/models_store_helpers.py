"""Write synthetic episodes into a real store file (test helper)."""

from __future__ import annotations

from backend import store as st
from backend.store import datasets
from models.episodes import EpisodeRecord


def record_episodes(store: st.Store, episodes: list[EpisodeRecord], task: str = "FlatHandleOpen"):
    """Record each synthetic episode as a complete replay-like episode; return their ids."""
    ids = []
    for ep in episodes:
        row = st.begin_episode(store, kind="raw", task=task, start_tool_pose=list(ep.start_pose))
        for t, step in enumerate(ep.steps):
            mode = "tactile" if step.mode_label > 0 else "visual"
            st.append_step(
                store,
                episode_id=row.id,
                t=0.1 * t,
                measured_pose=list(step.pose),
                desired_pose=list(step.pose),
                action=None if step.action is None else list(step.action),
                sts_mode=mode,
                mode_label=mode,
                images={"wrist": step.wrist_rgb, "sts": step.sts_rgb},
            )
        st.finish_episode(store, episode_id=row.id, outcome="success")
        ids.append(row.id)
    return ids


def make_dataset(store: st.Store, name: str, episode_ids: list[int]) -> None:
    datasets.create_dataset(store, name=name, episode_ids=episode_ids)
