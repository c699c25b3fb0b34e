"""A full disk: the write that does not fit is refused with a clear error, the rest of the
store is whole, and a rig recording on it aborts the episode and keeps running."""

from __future__ import annotations

import numpy as np
import pytest
from store_helpers import POSE, record, wrist_image

from backend import store as st


def _cap(store: st.Store, spare_pages: int = 4) -> None:
    """Let this thread's connection grow the file by only ``spare_pages`` pages more:
    SQLite then answers as on a full disk (SQLITE_FULL)."""
    db = store.db
    (pages,) = db.execute("PRAGMA page_count").fetchone()
    db.execute(f"PRAGMA max_page_count = {pages + spare_pages}")


def test_a_write_that_does_not_fit_is_refused_and_nothing_is_lost(store: st.Store) -> None:
    kept = record(store, steps=3)
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    st.append_step(
        store, episode_id=ep.id, t=0.0, measured_pose=POSE, desired_pose=POSE, sts_mode="tactile"
    )
    _cap(store)
    noise = np.random.default_rng(0).integers(0, 256, (120, 212, 3), dtype=np.uint8)
    with pytest.raises(st.StoreFull, match="is full, so nothing more can be written: free space"):
        for i in range(1, 20):
            st.append_step(
                store, episode_id=ep.id, t=0.1 * i, measured_pose=POSE, desired_pose=POSE,
                sts_mode="tactile", images={"wrist": wrist_image(i), "sts": noise},
            )  # fmt: skip
    assert store.integrity_check() == "ok"
    assert len(st.get_steps(store, episode_id=kept.id, images=True)) == 3
    steps = st.get_steps(store, episode_id=ep.id, images=True)
    assert len(steps) == st.get_episode(store, episode_id=ep.id).step_count  # whole steps only
    aborted = st.abort_episode(store, episode_id=ep.id, reason="the disk filled")
    assert aborted.status == "aborted" and aborted.step_count == len(steps)


def test_a_rig_recording_onto_a_full_disk_aborts_and_says_why(store: st.Store) -> None:
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos

    rig = HeadlessRig(store=store)
    try:
        _cap(store, spare_pages=40)  # room for a few steps of the demo, not all
        (result,) = collect_demos(rig, "GlassKnobOpen", [0])
        assert result.outcome == "aborted" and "disk holding the store" in result.reason
        assert "is full" in result.reason and "no longer recording" in result.reason
        assert rig.core.fault is None  # the rig itself goes on
        rig.core.tick()
    finally:
        rig.close()
    ep = st.get_episode(store, episode_id=result.episode_id)
    assert ep.status == "aborted" and "recording failed" in (ep.abort_reason or "")
    assert len(st.get_steps(store, episode_id=ep.id)) == ep.step_count > 0


def test_any_failure_to_record_a_step_ends_the_recording_not_the_rig(
    store: st.Store, monkeypatch: pytest.MonkeyPatch
) -> None:
    from backend.rig import recorder as recorder_module
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos

    real = recorder_module.st.append_step
    calls = []

    def flaky(*args, **kwargs):
        calls.append(1)
        if len(calls) == 5:
            raise OSError(5, "Input/output error")  # what a failing disk answers
        return real(*args, **kwargs)

    monkeypatch.setattr(recorder_module.st, "append_step", flaky)
    rig = HeadlessRig(store=store)
    try:
        (result,) = collect_demos(rig, "GlassKnobOpen", [0])
        assert result.outcome == "aborted" and "OSError" in result.reason
        rig.core.tick()  # the rig goes on
        assert rig.core.fault is None
    finally:
        rig.close()
    ep = st.get_episode(store, episode_id=result.episode_id)
    assert ep.status == "aborted" and "Input/output error" in (ep.abort_reason or "")
    assert ep.step_count == 4
