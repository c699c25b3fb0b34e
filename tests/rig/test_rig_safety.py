"""Deadman, faults and recovery on the hardware fake: motion stops, the episode being
recorded is aborted (kept for review), and motion waits for an explicit recover."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest

from backend import store as st
from backend.rig.errors import LeaseRequired, RigFaulted, SafetyError
from backend.rig.rig import Rig, RigConfig
from tests.fakes.fake_panda import FakePanda


def _wait(pred, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > end:
            raise AssertionError("condition not reached in time")
        time.sleep(0.01)


@pytest.fixture
def quick_lease_rig(fake: FakePanda, store: st.Store) -> Iterator[Rig]:
    """The hardware fake with a 0.5 s lease."""
    rig = Rig(lambda: fake, RigConfig(speed=5.0, lease_ttl_s=0.5), store=store).start()
    yield rig
    rig.stop()


def test_deadman_stops_motion_and_aborts_the_recording(
    quick_lease_rig: Rig, fake: FakePanda, store: st.Store
) -> None:
    fake_rig = quick_lease_rig
    op = fake_rig.lease.acquire("op").token
    fake_rig.reset("FlatHandleOpen", 0, token=op)
    fake_rig.set_freedrive(True, token=op)
    ep = fake_rig.start_recording(token=op, kind="raw")
    assert fake_rig.wait_ticks(3).freedrive
    # the operator's browser goes away: no heartbeat for longer than the 0.5 s lease
    _wait(lambda: fake_rig.latest.lease["holder"] is None)
    snap = fake_rig.wait_ticks(2)
    assert not snap.freedrive and snap.recording is None
    aborted = st.get_episode(store, episode_id=ep.id)
    assert aborted.status == "aborted" and "deadman" in aborted.abort_reason
    assert aborted.step_count >= 3  # what was recorded is kept for review
    with pytest.raises(LeaseRequired):
        fake_rig.set_freedrive(True, token=op)


def test_heartbeat_keeps_the_lease(quick_lease_rig: Rig) -> None:
    fake_rig = quick_lease_rig
    op = fake_rig.lease.acquire("op").token
    for _ in range(8):  # 0.8 s, longer than the 0.5 s lease
        time.sleep(0.1)
        fake_rig.lease.renew(op)
    assert fake_rig.lease.holds(op)


@pytest.mark.parametrize("raised", [False, True], ids=["reported", "raised"])
def test_fault_aborts_episode_and_needs_recovery(
    fake_rig: Rig, fake: FakePanda, store: st.Store, raised: bool
) -> None:
    op = fake_rig.lease.acquire("op").token
    ep = fake_rig.start_recording(token=op, kind="raw", task="GlassKnobOpen")
    fake_rig.wait_ticks(2)
    fake.inject_fault("cartesian reflex", raise_on_step=raised)
    _wait(lambda: fake_rig.latest.fault is not None)
    assert "cartesian reflex" in fake_rig.latest.fault["reason"]
    row = st.get_episode(store, episode_id=ep.id)
    assert row.status == "aborted" and "cartesian reflex" in row.abort_reason
    with pytest.raises(RigFaulted, match="recover"):
        fake_rig.apply_action([0.0] * 6, token=op)
    assert fake_rig.recover(token=op)["recovered"]
    fake_rig.wait_ticks(2)
    assert fake_rig.latest.fault is None
    fake_rig.apply_action([0.01, 0, 0, 0, 0, 0], token=op)


def test_leaving_the_workspace_box_faults_until_back_inside(fake_rig: Rig, fake: FakePanda) -> None:
    op = fake_rig.lease.acquire("op").token
    fake_rig.set_freedrive(True, token=op)
    fake.push(np.array([0.0, 0.0, -0.3]))  # pushed by hand below the box (z < 0.23 m)
    _wait(lambda: fake_rig.latest.fault is not None)
    assert "workspace box" in fake_rig.latest.fault["reason"]
    assert not fake_rig.latest.freedrive  # the arm holds
    fake_rig.recover(token=op)
    fake_rig.wait_ticks(3)
    assert fake_rig.latest.fault is None  # outside, but monitoring waits until back inside
    with pytest.raises(SafetyError, match="workspace box"):
        fake_rig.apply_action([0.0, 0.0, 0.01, 0, 0, 0], token=op)  # tool +z: down, further out
    fake_rig.apply_action([0.0, 0.0, -0.01, 0, 0, 0], token=op)  # up, back toward the box
    fake_rig.set_freedrive(True, token=op)  # the operator guides it back by hand
    fake.push(np.array([0.0, 0.0, 0.3]))
    fake_rig.wait_ticks(3)
    assert fake_rig.latest.fault is None
    fake.push(np.array([0.0, 0.0, -0.3]))
    _wait(lambda: fake_rig.latest.fault is not None)  # inside again: monitored again
