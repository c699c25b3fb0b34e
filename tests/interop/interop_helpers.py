"""What the interop tests compare: stored steps without their episode id, datasets' episodes."""

from __future__ import annotations

from typing import Any

import numpy as np

from backend import store as st


def signals(store: st.Store, episode_id: int) -> list[dict[str, Any]]:
    """Every stored field of every step except the episode id (and the frames)."""
    out = []
    for s in st.get_steps(store, episode_id=episode_id):
        d = s.to_dict()
        d.pop("episode_id")
        out.append(d)
    return out


def frames(store: st.Store, episode_id: int, camera: str) -> np.ndarray:
    steps = st.get_steps(store, episode_id=episode_id, images=True, cameras=(camera,))
    return np.stack([np.asarray(s.images[camera]) for s in steps])


def episodes_of(store: st.Store, dataset: str) -> list[st.Episode]:
    return [st.get_episode(store, episode_id=i) for i in st.resolve_dataset(store, name=dataset)]
