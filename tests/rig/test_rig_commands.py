"""The rig thread on the twin: commands move the arm, snapshots carry images and F~,
the lease serialises clients, and unsafe commands are refused without effect."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backend.rig.errors import LeaseHeld, LeaseRequired, SafetyError
from backend.rig.rig import Rig
from sim.errors import UnknownTaskError


@pytest.fixture
def holder(twin_rig: Rig):
    """The holder's lease token."""
    token = twin_rig.lease.acquire("op").token
    twin_rig.reset("FlatHandleOpen", 1, token=token)
    yield token
    if twin_rig.lease.holds(token):
        twin_rig.lease.release(token)


def test_snapshot_has_images_pose_and_tactile_wrench(twin_rig: Rig, holder: str) -> None:
    snap = twin_rig.wait_ticks(3)
    assert snap.kind == "twin" and snap.task == "FlatHandleOpen" and snap.seed == 1
    assert snap.images["wrist"].shape == (120, 212, 3)
    assert snap.images["sts"].shape == (120, 212, 3)
    assert snap.sts_mode == "tactile" and snap.wrench is not None and snap.wrench.shape == (4,)
    assert snap.sts_reference  # the untouched first tactile frame became the reference
    assert snap.truth is not None and "door_angle" in snap.truth
    assert snap.lease["holder"] == "op"
    assert snap.to_json("jpeg")["images"]["sts"]["data"]


def test_visual_mode_has_no_wrench_and_tactile_rereferences(twin_rig: Rig, holder: str) -> None:
    twin_rig.set_sts_mode("visual", token=holder)
    snap = twin_rig.wait_ticks(2)
    assert snap.sts_mode == "visual" and snap.wrench is None and not snap.contact
    twin_rig.set_sts_mode("tactile", token=holder)
    snap = twin_rig.wait_ticks(3)
    assert snap.sts_mode == "tactile" and snap.sts_reference
    assert np.allclose(snap.wrench, 0.0, atol=1e-6)  # fresh reference, nothing touching


def test_action_moves_the_desired_pose_in_the_tool_frame(twin_rig: Rig, holder: str) -> None:
    before = twin_rig.latest.desired_pos.copy()
    out = twin_rig.apply_action([0.0, 0.0, -0.01, 0.0, 0.0, 0.0], token=holder)
    assert out["applied"] == [0.0, 0.0, -0.01, 0.0, 0.0, 0.0]
    assert math.isclose(np.linalg.norm(np.array(out["desired_pos"]) - before), 0.01, rel_tol=1e-6)


def test_second_client_is_refused_naming_the_holder(twin_rig: Rig, holder: str) -> None:
    with pytest.raises(LeaseHeld, match="'op'"):
        twin_rig.apply_action([0.0] * 6, token="intruder")
    with pytest.raises(LeaseHeld, match="'op'"):
        twin_rig.lease.acquire("intruder")
    twin_rig.lease.release(holder)
    with pytest.raises(LeaseRequired, match="acquire"):
        twin_rig.apply_action([0.0] * 6, token=holder)  # a released token is void
    intruder = twin_rig.lease.acquire("intruder").token
    twin_rig.apply_action([0.0] * 6, token=intruder)
    twin_rig.lease.release(intruder)


@pytest.mark.parametrize(
    ("command", "kwargs", "match"),
    [
        ("pose", {"pos": [2.0, 0.0, 0.4], "quat": [1, 0, 0, 0]}, "workspace box"),
        ("pose", {"pos": [0.5, 0.0, 0.4], "quat": [2, 0, 0, 0]}, "unit norm"),
        ("pose", {"pos": [float("nan"), 0.0, 0.4], "quat": [1, 0, 0, 0]}, "non-finite"),
        ("action", {"delta": [0.2, 0, 0, 0, 0, 0]}, "per-step cap"),
        ("action", {"delta": [0, 0, 0, 0, 0, 0.5]}, "per-step cap"),
        ("action", {"delta": [0, 0, float("inf"), 0, 0, 0]}, "non-finite"),
        ("action", {"delta": [0, 0, 0]}, "6 numbers"),
        ("move_to_joints", {"q": [0, 0, 0, 0, 0, 0, 0]}, "joint 4"),
    ],
)
def test_unsafe_commands_are_refused_and_change_nothing(
    twin_rig: Rig, holder: str, command: str, kwargs: dict, match: str
) -> None:
    before = twin_rig.robot_state()
    with pytest.raises(SafetyError, match=match):
        twin_rig.call(command, token=holder, **kwargs)
    after = twin_rig.robot_state()
    assert np.array_equal(after.desired_pos, before.desired_pos)
    assert np.array_equal(after.desired_quat, before.desired_quat)


def test_pose_jump_beyond_one_step_is_refused(twin_rig: Rig, holder: str) -> None:
    snap = twin_rig.latest
    far = (snap.desired_pos + np.array([0.0, 0.0, 0.08])).tolist()
    with pytest.raises(SafetyError, match="per command"):
        twin_rig.set_desired_pose(far, snap.desired_quat.tolist(), token=holder)
    near = (snap.desired_pos + np.array([0.0, 0.0, 0.02])).tolist()
    out = twin_rig.set_desired_pose(near, snap.desired_quat.tolist(), token=holder)
    assert np.allclose(out["desired_pos"], near)


def test_unknown_task_lists_the_valid_ones(twin_rig: Rig, holder: str) -> None:
    with pytest.raises(UnknownTaskError, match="FlatHandleOpen"):
        twin_rig.reset("OpenTheFridge", 0, token=holder)
