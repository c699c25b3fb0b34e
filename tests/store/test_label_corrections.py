"""Mode-switch corrections: stored beside the committed replay with who and when, the
latest in effect, the recorded labels untouched, and what a copying re-replay uses."""

from __future__ import annotations

from pathlib import Path

import pytest

from backend import store as st
from backend.workflows.service import copied_switch
from sim.configs import ConfigError

POSE = [0.5, 0.0, 0.4, 1.0, 0.0, 0.0, 0.0]


def _replay(
    store: st.Store, switch: int, n: int = 8, mode_policy: str = "switch"
) -> tuple[int, int]:
    raw = st.begin_episode(store, kind="raw", task="GlassKnobOpen")
    for k in range(n):
        st.append_step(
            store,
            episode_id=raw.id,
            t=0.1 * k,
            measured_pose=POSE,
            desired_pose=POSE,
            sts_mode="tactile",
        )
    st.finish_episode(store, episode_id=raw.id, outcome="success")
    rep = st.begin_episode(
        store,
        kind="replay",
        task="GlassKnobOpen",
        parent_id=raw.id,
        settings={"mode_policy": mode_policy, "label_source": "operator"},
    )
    for k in range(n):
        mode = "tactile" if k >= switch else "visual"
        st.append_step(
            store,
            episode_id=rep.id,
            t=0.1 * k,
            measured_pose=POSE,
            desired_pose=POSE,
            sts_mode=mode,
            mode_label=mode,
        )
    st.finish_episode(store, episode_id=rep.id, outcome="success")
    return raw.id, rep.id


def test_a_correction_is_kept_with_provenance_and_used_by_a_copying_replay(tmp_path: Path):
    with st.Store.open_in(tmp_path) as store:
        raw, rep = _replay(store, switch=5)
        assert st.effective_switch_step(store, episode_id=rep) == 5 == copied_switch(store, raw)
        first = st.correct_switch_step(store, episode_id=rep, switch_step=3, corrected_by="ui-0")
        assert (first.recorded_step, first.switch_step, first.corrected_by) == (5, 3, "ui-0")
        assert first.corrected_at.startswith("20")  # UTC ISO 8601
        st.correct_switch_step(store, episode_id=rep, switch_step=2, corrected_by="ui-1")
        assert [c.switch_step for c in st.label_corrections(store, episode_id=rep)] == [3, 2]
        assert st.effective_switch_step(store, episode_id=rep) == 2 == copied_switch(store, raw)
        labels = [s.mode_label for s in st.get_steps(store, episode_id=rep)]
        assert labels.index("tactile") == 5  # the committed episode did not change
        for bad, why in ((8, "outside the replay's steps 0 to 7"), (-1, "outside"), (2.5, "whole")):
            with pytest.raises(st.InvalidValue, match=why):
                st.correct_switch_step(store, episode_id=rep, switch_step=bad, corrected_by="x")
        with pytest.raises(st.InvalidValue, match="only replays"):
            st.correct_switch_step(store, episode_id=raw, switch_step=1, corrected_by="x")
        with pytest.raises(st.NotFound):
            st.correct_switch_step(store, episode_id=999, switch_step=1, corrected_by="x")
    with st.Store.open_in(tmp_path) as store:  # survives reopening the file
        assert st.effective_switch_step(store, episode_id=rep) == 2


def test_a_press_as_the_count_in_ends_is_a_switch_at_step_0_and_tactile_only_is_none(
    tmp_path: Path,
):
    with st.Store.open_in(tmp_path) as store:
        raw, rep = _replay(store, switch=0)  # the operator pressed on the first step
        assert st.effective_switch_step(store, episode_id=rep) == 0 == copied_switch(store, raw)
        c = st.correct_switch_step(store, episode_id=rep, switch_step=3, corrected_by="ui-0")
        assert c.recorded_step == 0
        raw2, only = _replay(store, switch=0, mode_policy="tactile_only")
        assert st.effective_switch_step(store, episode_id=only) is None
        with pytest.raises(ConfigError, match="no earlier replay with a mode switch"):
            copied_switch(store, raw2)
