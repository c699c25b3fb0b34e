"""The impedance controller: holding, tracking, contact force, freedrive, limits, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sim.controller import STIFF
from sim.errors import ActionError
from sim.twin import Twin


def _settle(twin: Twin, seconds: float) -> None:
    for _ in range(round(seconds * twin.config.control_hz)):
        twin.step_control()


def test_holds_its_pose_under_gravity(twin: Twin):
    twin.reset("GlassKnobOpen", 2)
    start, _ = twin.tool_pose()
    _settle(twin, 2.0)
    assert np.linalg.norm(twin.tool_pose()[0] - start) < 0.002


def test_tracks_a_step_of_the_carrot(twin: Twin):
    twin.reset("GlassKnobOpen", 2)
    pos, quat = twin.tool_pose()
    twin.set_desired_pose(pos + np.array([-0.04, 0.0, 0.03]), quat)
    _settle(twin, 0.3)
    midway = np.linalg.norm(twin.tool_pose()[0] - (pos + [-0.04, 0, 0.03]))
    _settle(twin, 2.2)
    errors = []
    for _ in range(5):  # the released system's gains leave it slightly underdamped
        twin.step_control()
        errors.append(np.linalg.norm(twin.tool_pose()[0] - (pos + [-0.04, 0, 0.03])))
    assert midway < 0.04  # moving toward it
    assert np.mean(errors) < 0.002


def test_contact_force_at_rest_equals_stiffness_times_error(twin: Twin):
    """Press the membrane 1 cm into the closed glass-knob door (toward its hinge)."""
    twin.reset("GlassKnobOpen", 0)
    point, press = twin.doors.contact_point("knob")
    _, quat = twin.tool_pose()
    twin.set_desired_pose(point + 0.012 * press, quat)
    _settle(twin, 3.0)
    contact, wrench = twin.contact_wrench()
    assert contact
    err = twin.controller.pose_error()[:3]
    rot = twin.data.site_xmat[twin.tool_site].reshape(3, 3)
    force_world = rot @ wrench[:3]
    expected = STIFF.k_trans * err  # the arm pushes the knob with K e ...
    assert np.linalg.norm(expected) > 3.0
    # ... and the knob pushes the membrane back with the same force
    np.testing.assert_allclose(
        -force_world, expected, rtol=0.05, atol=0.05 * np.linalg.norm(expected)
    )


def test_freedrive_lets_a_small_hand_force_move_the_arm(twin: Twin):
    twin.reset("GlassKnobOpen", 3)
    start, _ = twin.tool_pose()
    twin.set_freedrive(True)
    twin.set_hand_force([0.0, 0.0, 3.0])
    _settle(twin, 1.0)
    twin.set_hand_force([0.0, 0.0, 0.0])
    moved = twin.tool_pose()[0] - start
    twin.set_freedrive(False)
    assert moved[2] > 0.02  # 3 N lifts the limp arm by centimetres in a second
    # the same push barely moves the stiff arm
    twin.reset("GlassKnobOpen", 3)
    start, _ = twin.tool_pose()
    twin.set_hand_force([0.0, 0.0, 3.0])
    _settle(twin, 1.0)
    twin.set_hand_force([0.0, 0.0, 0.0])
    assert twin.tool_pose()[0][2] - start[2] < 0.008


def test_joint_and_torque_limits_hold_when_commanded_out_of_reach(twin: Twin):
    twin.reset("FlatHandleOpen", 0)
    _, quat = twin.tool_pose()
    twin.set_desired_pose(np.array([1.4, 0.9, 1.3]), quat)  # far beyond the Panda's reach
    lo, hi = twin.model.jnt_range[:7, 0], twin.model.jnt_range[:7, 1]
    limits = twin.model.actuator_ctrlrange[:7, 1]
    for _ in range(30):
        twin.step_control()
        q = twin.q()
        assert np.all(q >= lo - 0.02) and np.all(q <= hi + 0.02)
        assert np.all(np.abs(twin.joint_torques()) <= limits + 1e-9)


@pytest.mark.parametrize(
    "action",
    [np.array([np.nan, 0, 0, 0, 0, 0]), np.array([0, 0, np.inf, 0, 0, 0]), np.zeros(5)],
    ids=["nan", "inf", "short"],
)
def test_bad_action_is_refused_and_the_arm_holds(twin: Twin, action):
    twin.reset("GlassKnobOpen", 1)
    before = twin.desired_pose()
    with pytest.raises(ActionError, match="action"):
        twin.apply_action(action)
    after = twin.desired_pose()
    np.testing.assert_array_equal(before[0], after[0])
    np.testing.assert_array_equal(before[1], after[1])
    _settle(twin, 0.5)
    assert np.linalg.norm(twin.tool_pose()[0] - before[0]) < 0.002


def test_over_cap_action_is_refused_when_strict_and_capped_otherwise(twin: Twin):
    twin.reset("GlassKnobOpen", 1)
    before = twin.desired_pose()
    with pytest.raises(ActionError, match="cap"):
        twin.apply_action(np.array([0.2, 0, 0, 0, 0, 0]), strict=True)
    np.testing.assert_array_equal(before[0], twin.desired_pose()[0])
    applied = twin.apply_action(np.array([0.2, 0, 0, 0, 0, 0.5]))
    assert np.isclose(np.linalg.norm(applied[:3]), 0.05) and np.isclose(
        np.linalg.norm(applied[3:]), 0.08
    )


def test_non_finite_desired_pose_is_refused(twin: Twin):
    twin.reset("GlassKnobOpen", 1)
    with pytest.raises(ActionError, match="finite"):
        twin.set_desired_pose(np.array([np.nan, 0, 0]), np.array([1.0, 0, 0, 0]))
    with pytest.raises(ActionError, match="unit"):
        twin.set_desired_pose(np.zeros(3), np.array([2.0, 0, 0, 0]))
