"""The twin's rig renders its cameras only while someone looks or records.

An idle studio (no tab open, no stream, nothing recording) publishes snapshots without
images; as soon as a viewer subscribes, or an episode records, every snapshot carries
both cameras again and F~ reads against the untouched membrane as before.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from backend import store as st
from backend.rig.rig import Rig, RigConfig

_TOKENS: dict[int, str] = {}  # each test rig's lease token, taken as "op"


@pytest.fixture
def idle_rig(store: st.Store) -> Iterator[Rig]:
    from backend.rig.twin_robot import TwinRobot

    rig = Rig(lambda: TwinRobot(render=True), RigConfig(speed=4.0, lease_ttl_s=5.0), store=store)
    rig.start()
    _TOKENS[id(rig)] = rig.lease.acquire("op").token
    rig.reset("GlassKnobOpen", 0, token=_TOKENS[id(rig)])
    yield rig
    rig.stop()


def test_idle_rig_skips_images_and_a_viewer_brings_them_back(idle_rig: Rig) -> None:
    snap = idle_rig.wait_ticks(3)
    assert snap.images == {}, "nobody watches: no camera should be rendered"
    assert snap.wrench is None or np.allclose(snap.wrench, 0.0)

    seen: list[dict] = []
    unsubscribe = idle_rig.hub.subscribe(lambda s: seen.append(dict(s.images)))
    try:
        idle_rig.wait_ticks(4)
        assert set(seen[-1]) == {"wrist", "sts"}
        assert seen[-1]["sts"].shape == (120, 212, 3)
        snap = idle_rig.wait_ticks(2)
        assert snap.sts_reference and snap.wrench is not None
    finally:
        unsubscribe()
    idle_rig.wait_ticks(3)
    assert idle_rig.latest.images == {}


def test_unwatched_recording_still_stores_both_cameras(idle_rig: Rig, store: st.Store) -> None:
    ep = idle_rig.start_recording(token=_TOKENS[id(idle_rig)], kind="raw")
    idle_rig.wait_ticks(5)
    ep = idle_rig.stop_recording(token=_TOKENS[id(idle_rig)])
    cameras = {cam for _i, cam, _fmt in st.frame_index(store, episode_id=ep.id)}
    steps = st.get_steps(store, episode_id=ep.id, images=True)
    assert cameras == {"wrist", "sts"} and len(steps) >= 4
    assert all(set(s.images) == {"wrist", "sts"} for s in steps)


def test_an_idle_real_time_rig_lets_the_twin_rest_a_fast_one_does_not(store: st.Store) -> None:
    """Resting periods cost nothing in real time; a rig running as fast as it can would
    spin them back to back, so it never rests (its HTTP threads need the GIL)."""
    from backend.rig.twin_robot import TwinRobot

    for realtime, rests in ((True, True), (False, False)):
        config = RigConfig(realtime=realtime, speed=8.0, lease_ttl_s=5.0)
        rig = Rig(lambda: TwinRobot(render=False), config, store=store)
        rig.start()
        try:
            token = rig.lease.acquire("op").token
            rig.reset("GlassKnobOpen", 0, token=token)
            rig.wait_ticks(60)  # settles (6 s of twin time), then may rest
            twin = rig._core.backend._tw()  # type: ignore[union-attr]
            assert (twin.rested_periods > 0) == rests, (realtime, twin.rested_periods)
            if rests:  # a recording steps the physics every period
                before = twin.rested_periods
                ep = rig.start_recording(token=token, kind="raw")
                rig.wait_ticks(5)
                rig.stop_recording(token=token)
                assert st.get_episode(store, episode_id=ep.id).step_count >= 4
                assert twin.rested_periods <= before + 1
        finally:
            rig.stop()
