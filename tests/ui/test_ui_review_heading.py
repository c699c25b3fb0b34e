"""The Review tab's heading line of an opened episode (no browser needed)."""

from __future__ import annotations

import numpy as np

from backend import store as st
from studio.ui.review import heading


def test_an_aborted_episode_says_why_as_a_deleted_one_does(tmp_path):
    with st.Store.open_in(tmp_path) as store:
        ep = st.begin_episode(store, kind="rollout", task="GlassKnobOpen", seed=1000)
        st.append_step(
            store, episode_id=ep.id, t=0.0,
            measured_pose=[0.5, 0, 0.5, 1, 0, 0, 0], desired_pose=[0.5, 0, 0.5, 1, 0, 0, 0],
            sts_mode="visual", images={"wrist": np.zeros((120, 212, 3), np.uint8)},
        )  # fmt: skip
        why = "policy action refused at step 56: ...; the finger never touched the handle"
        st.abort_episode(store, episode_id=ep.id, reason=why)
        line = heading(st.get_episode(store, episode_id=ep.id))
        assert line.startswith(f"**Episode {ep.id}** rollout · GlassKnobOpen · seed 1000")
        assert line.endswith(f"aborted: {why}")
        st.delete_episode(store, episode_id=ep.id, reason="a bad start")
        assert heading(st.get_episode(store, episode_id=ep.id)).endswith("deleted: a bad start")
        st.purge_episodes(store, episode_ids=[ep.id])
        line = heading(st.get_episode(store, episode_id=ep.id))
        assert "deleted: a bad start · purged 20" in line and "steps and frames removed" in line


def test_a_twin_episode_names_the_sts_optics_that_drew_its_frames(tmp_path):
    with st.Store.open_in(tmp_path) as store:
        twin = st.begin_episode(
            store, kind="raw", task="GlassKnobOpen", seed=1, settings={"sts_optics": "narrow"}
        )
        other = st.begin_episode(store, kind="raw", task="GlassKnobOpen", seed=2)
        assert heading(st.get_episode(store, episode_id=twin.id)).endswith(
            " · twin STS optics narrow"
        )
        assert "optics" not in heading(st.get_episode(store, episode_id=other.id))
