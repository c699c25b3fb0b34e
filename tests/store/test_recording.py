"""Recording episodes: what goes in comes back, and committed episodes never change."""

from __future__ import annotations

import numpy as np
import pytest
from store_helpers import JOINTS, POSE, record, sts_image, wrist_image

from backend import store as st


def test_recorded_episode_reads_back_with_lossless_sts_frames(store: st.Store) -> None:
    ep = record(store, steps=4, settings={"force_matching": {"axes": ["normal"]}})
    assert ep.status == "complete" and ep.step_count == 4 and ep.outcome == "success"
    assert ep.settings == {"force_matching": {"axes": ["normal"]}}
    assert ep.start_joints == JOINTS and ep.start_tool_pose == POSE

    steps = st.get_steps(store, episode_id=ep.id, images=True)
    assert [s.index for s in steps] == [0, 1, 2, 3]
    assert steps[2].wrench == [0.0, pytest.approx(0.2), 1.0, 0.0]
    assert steps[0].sts_mode == "visual" and steps[1].sts_mode == "tactile"
    assert steps[1].contact and steps[1].ground_truth == {"contact": True, "door_angle": 0.01}
    np.testing.assert_array_equal(steps[3].images["sts"], sts_image(3))  # lossless: exact
    wrist = steps[3].images["wrist"].astype(int)  # JPEG: close
    assert wrist.shape == (120, 212, 3) and np.abs(wrist - wrist_image(3)).mean() < 4

    without = st.get_steps(store, episode_id=ep.id)
    assert without[0].images == {} and without[0].measured_pose == POSE

    frame = st.get_frame(store, episode_id=ep.id, index=1, camera="sts")
    assert frame.format == "zstd" and frame.data.startswith(b"STSZ")  # the default layout
    assert st.get_frame(store, episode_id=ep.id, index=1, camera="wrist").media_type == "image/jpeg"


def test_a_store_can_keep_sts_frames_as_png_and_reads_both_layouts(store_path) -> None:
    with st.Store.open(store_path, sts_format="png") as store:
        old = record(store, steps=3)
    with st.Store.open(store_path) as store:  # the default again: zstd
        new = record(store, steps=3)
        for ep, fmt in ((old, "png"), (new, "zstd")):
            assert {
                f for _i, cam, f in st.frame_index(store, episode_id=ep.id) if cam == "sts"
            } == {fmt}
            steps = st.get_steps(store, episode_id=ep.id, images=True)
            for s in steps:
                np.testing.assert_array_equal(s.images["sts"], sts_image(s.index))
    with pytest.raises(st.InvalidValue, match=r"sts_format.*'zstd', 'png'"):
        st.Store.open(store_path, sts_format="jpeg")  # type: ignore[arg-type]


def test_steps_of_a_committed_episode_are_refused(store: st.Store) -> None:
    ep = record(store, steps=2)
    with pytest.raises(st.EpisodeClosed, match="episode 1 is complete"):
        st.append_step(
            store, episode_id=ep.id, t=1.0, measured_pose=POSE, desired_pose=POSE, sts_mode="visual"
        )
    with pytest.raises(st.EpisodeClosed):
        st.finish_episode(store, episode_id=ep.id, outcome="failure")
    with pytest.raises(st.EpisodeClosed):
        st.abort_episode(store, episode_id=ep.id, reason="too late")
    # Even raw SQL cannot rewrite history: triggers guard the file itself.
    with pytest.raises(Exception, match="never change"):
        store.db.execute("UPDATE steps SET t = 9 WHERE episode_id = ?", (ep.id,))
    with pytest.raises(Exception, match="never changes"):
        store.db.execute("UPDATE episodes SET task = 'x' WHERE id = ?", (ep.id,))
    assert st.get_episode(store, episode_id=ep.id).step_count == 2


def test_abort_keeps_the_episode_for_review(store: st.Store) -> None:
    ep = st.begin_episode(store, kind="rollout", task="GlassKnobClose")
    st.append_step(
        store, episode_id=ep.id, t=0, measured_pose=POSE, desired_pose=POSE, sts_mode="visual"
    )
    aborted = st.abort_episode(store, episode_id=ep.id, reason="reflex: force limit")
    assert aborted.status == "aborted" and aborted.abort_reason == "reflex: force limit"
    assert aborted.step_count == 1 and aborted.ended_at is not None


def test_replay_needs_its_raw_parent(store: st.Store) -> None:
    raw = record(store, steps=1, images=False)
    replay = record(store, steps=1, kind="replay", images=False, parent_id=raw.id)
    assert replay.parent_id == raw.id
    with pytest.raises(st.InvalidValue, match="parent_id: a replay needs parent_id"):
        st.begin_episode(store, kind="replay", task="FlatHandleOpen")
    with pytest.raises(st.InvalidValue, match="parent must be a raw demo"):
        st.begin_episode(store, kind="replay", task="FlatHandleOpen", parent_id=replay.id)
    with pytest.raises(st.NotFound, match="episode 42 not found"):
        st.begin_episode(store, kind="replay", task="FlatHandleOpen", parent_id=42)
    with pytest.raises(st.NotFound, match="calibration 7 not found"):
        st.begin_episode(store, kind="raw", task="FlatHandleOpen", calibration_id=7)


def test_time_may_not_run_backwards(store: st.Store) -> None:
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    st.append_step(
        store, episode_id=ep.id, t=0.2, measured_pose=POSE, desired_pose=POSE, sts_mode="visual"
    )
    with pytest.raises(st.InvalidValue, match="before the previous step"):
        st.append_step(
            store, episode_id=ep.id, t=0.1, measured_pose=POSE, desired_pose=POSE, sts_mode="visual"
        )
    assert st.get_episode(store, episode_id=ep.id).step_count == 1


def test_closing_the_store_aborts_what_it_was_recording(store_path) -> None:
    store = st.Store.open(store_path)
    done = record(store, steps=1, images=False)
    open_ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    store.close()
    with st.Store.open(store_path) as again:
        assert st.get_episode(again, episode_id=done.id).status == "complete"
        closed = st.get_episode(again, episode_id=open_ep.id)
        assert closed.status == "aborted" and closed.abort_reason == "store closed while recording"


@pytest.mark.parametrize("sts_format", ["zstd", "png"])
def test_noisy_sts_frames_stay_lossless(store_path, sts_format: str) -> None:
    """Pure noise comes back exactly (PNG: a frame deflate cannot shrink is stored
    uncompressed, still as an exact PNG)."""
    store = st.Store.open(store_path, sts_format=sts_format)  # type: ignore[arg-type]
    noisy = np.random.default_rng(0).integers(0, 256, (120, 212, 3), dtype=np.uint8)
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    st.append_step(
        store,
        episode_id=ep.id,
        t=0,
        measured_pose=POSE,
        desired_pose=POSE,
        sts_mode="tactile",
        images={"sts": noisy, "wrist": noisy[:, :, 0].copy()},
    )
    (step,) = st.get_steps(store, episode_id=ep.id, images=True)
    np.testing.assert_array_equal(step.images["sts"], noisy)
    assert step.images["wrist"].shape == (120, 212)  # grey frames keep one channel
    frame = st.get_frame(store, episode_id=ep.id, index=0, camera="sts")
    assert frame.format == sts_format
    assert frame.data.startswith(b"\x89PNG" if sts_format == "png" else b"STSZ")
    store.close()
