"""The panda-python backend on the rig, against the fake of panda_py and video cameras:
the membrane as the tool frame, DESIGN's impedance, joint moves to the start joints with
the null-space target, freedrive, the safety box, and faults that wait for a recover."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from backend.rig.backends import make_robot
from backend.rig.errors import NotSupportedError, RigFaulted, RobotError, SafetyError
from backend.rig.panda import PandaRobot
from backend.rig.rig import Rig, RigConfig
from backend.rig.rigfile import RigFile, load_rigfile
from tests.fakes import fake_panda_py, fake_serial
from tests.fakes.fake_panda_py import FakeArm
from tests.rig.panda_rig import LED_PORT, START_JOINTS, TOOL_OFFSET, rig_toml, write_rig

HOST = "172.16.0.9"


_TOKENS: dict[int, str] = {}  # each test rig's lease token, taken as "op"


def op(rig: Rig) -> str:
    """The lease token the test's operator got for ``rig``."""
    return _TOKENS[id(rig)]


@pytest.fixture
def rigfile(tmp_path: Path) -> RigFile:
    return load_rigfile(write_rig(tmp_path, HOST))


@pytest.fixture
def rig(rigfile: RigFile) -> Iterator[Rig]:
    config = RigConfig(speed=5.0, lease_ttl_s=5.0, limits=rigfile.safety_limits(), sts=rigfile.sts)
    r = Rig(lambda: PandaRobot(rigfile), config)
    r.hub.add_watcher(lambda: True)  # a viewer watches: the cameras are read every period
    r.start()
    _TOKENS[id(r)] = r.lease.acquire("op").token
    yield r
    r.stop()


@pytest.fixture
def arm(rig: Rig) -> FakeArm:
    return fake_panda_py.ARMS[HOST]


def _controls(arm: FakeArm) -> list:
    return arm.controller.controls  # type: ignore[union-attr]


def test_importing_and_building_the_backend_needs_no_panda_python(tmp_path: Path) -> None:
    if importlib.util.find_spec("panda_py") is not None:
        pytest.skip("panda-python is installed here; this checks a machine without it")
    path = tmp_path / "rig.toml"
    write_rig(tmp_path, HOST)
    path.write_text(rig_toml(HOST).replace('module = "tests.fakes.fake_panda_py"', ""))
    robot = make_robot("panda", rig=path)  # built without importing panda_py
    with pytest.raises(RobotError, match=r"panda-python is not installed.*--robot twin"):
        Rig(lambda: robot).start()


def test_the_tool_is_the_membrane_held_by_design_impedance(rig: Rig, arm: FakeArm) -> None:
    ctrl = arm.controller
    assert isinstance(ctrl, fake_panda_py.controllers.CartesianImpedance)
    assert np.allclose(np.diag(ctrl.impedance), [750, 750, 750, 15, 15, 15])
    assert np.allclose(ctrl.impedance, np.diag(np.diag(ctrl.impedance)))
    # damping = ratio * 2 sqrt(K): DESIGN's 37 Ns/m translational
    assert ctrl.damping_ratio * 2 * np.sqrt(750) == pytest.approx(37.0, abs=0.05)
    assert ctrl.nullspace_stiffness == 10.0
    # the rig's tool pose is the membrane: flange pose composed with the rig file's offset
    flange = arm.flange()
    membrane = flange[:3, 3] + flange[:3, :3] @ np.array(TOOL_OFFSET)
    snap = rig.latest
    assert np.allclose(snap.tool_pos, membrane, atol=1e-9)
    assert np.allclose(snap.desired_pos, membrane, atol=1e-9)  # stiff, holding here
    # ... and the robot's own end-effector frame was moved there (set_ee), past the hand
    assert not np.allclose(arm.F_T_NE, np.eye(4))
    assert np.allclose((arm.F_T_NE @ arm.NE_T_EE)[:3, 3], TOOL_OFFSET)
    # cameras from the video files, the STS processed into F~ like on the twin
    snap = rig.wait_ticks(3)
    assert snap.images["wrist"].shape == (120, 212, 3)
    assert snap.images["sts"].shape == (120, 212, 3)
    assert snap.sts_mode == "tactile" and snap.wrench is not None


def test_state_carries_the_estimated_external_wrench(rig: Rig, arm: FakeArm) -> None:
    arm.wrench = np.array([1.0, -2.0, 5.0, 0.1, 0.0, -0.2])
    state = rig.robot_state()
    assert state.external_wrench is not None
    assert np.allclose(state.external_wrench, arm.wrench)
    assert state.extra["robot_mode"] == "kMove"
    snap = rig.wait_ticks(2)  # ... and so does every snapshot (GET /rig/state)
    assert np.allclose(snap.external_wrench, arm.wrench)
    assert snap.to_json()["external_wrench"] == pytest.approx(list(arm.wrench))


def test_reset_moves_in_joint_space_to_the_start_joints(rig: Rig, arm: FakeArm) -> None:
    rig.reset("GlassKnobOpen", seed=4, token=op(rig))
    assert np.allclose(arm.joint_moves[-1], START_JOINTS["GlassKnobOpen"])
    assert np.allclose(arm.q, START_JOINTS["GlassKnobOpen"])
    # stiff again, holding the start pose, the start joints as the null-space target
    pos, _xyzw, q_null = _controls(arm)[-1]
    assert np.allclose(q_null, START_JOINTS["GlassKnobOpen"])
    snap = rig.wait_ticks(1)
    assert np.allclose(snap.tool_pos, pos) and np.allclose(snap.desired_pos, pos)
    with pytest.raises(RobotError, match=r"no start joints for task 'FlatHandleClose'.*"):
        rig.reset("FlatHandleClose", token=op(rig))


def test_calibration_starts_from_its_own_start_joints(tmp_path: Path) -> None:
    path = write_rig(tmp_path, HOST)
    robot = PandaRobot(load_rigfile(path))
    robot.connect()
    try:
        with pytest.raises(NotSupportedError, match=r"add start_joints.calibration"):
            robot.reset_calibration(seed=0)
    finally:
        robot.disconnect()
    q = [0.0, -0.28, 0.0, -2.25, 0.0, 1.95, 0.785]
    path.write_text(rig_toml(HOST).replace("[workspace]", f"calibration = {q}\n\n[workspace]"))
    robot = PandaRobot(load_rigfile(path))
    robot.connect()
    try:
        robot.reset_calibration(seed=0)
        assert np.allclose(fake_panda_py.ARMS[HOST].joint_moves[-1], q)
        assert not robot.freedrive and robot.fault is None
    finally:
        robot.disconnect()


def test_freedrive_is_teaching_mode_and_stiff_again_where_it_was_left(
    rig: Rig, arm: FakeArm
) -> None:
    rig.set_freedrive(True, token=op(rig))
    assert arm.controller == "teaching"
    before = rig.wait_ticks(1).tool_pos
    arm.push([0.03, -0.02, 0.0])  # someone moves the arm by hand
    moved = rig.wait_ticks(2)
    assert moved.freedrive and np.allclose(moved.tool_pos - before, [0.03, -0.02, 0.0])
    rig.set_freedrive(False, token=op(rig))
    snap = rig.wait_ticks(2)
    assert isinstance(arm.controller, fake_panda_py.controllers.CartesianImpedance)
    assert not snap.freedrive and np.allclose(snap.desired_pos, moved.tool_pos)
    assert np.allclose(snap.tool_pos, moved.tool_pos)


def test_actions_move_the_membrane_and_the_box_refuses_a_target_outside(
    rig: Rig, arm: FakeArm
) -> None:
    start = rig.latest.tool_pos.copy()
    rig.apply_action([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], token=op(rig))  # tool +z: world down
    snap = rig.wait_ticks(2)
    assert np.allclose(snap.tool_pos, start + [0.0, 0.0, -0.02], atol=1e-9)
    sent = len(_controls(arm))
    outside = [0.46, 0.0, 0.28]  # below the rig file's box (z >= 0.30)
    with pytest.raises(SafetyError, match="outside the workspace box"):
        rig.set_desired_pose(outside, rig.latest.tool_quat, token=op(rig))
    assert len(_controls(arm)) == sent  # nothing reached the robot
    assert np.allclose(rig.wait_ticks(1).tool_pos, snap.tool_pos)


def test_a_lost_connection_is_a_fault_until_an_explicit_recover(rig: Rig, arm: FakeArm) -> None:
    arm.unplug()
    snap = rig.wait_ticks(2)
    assert snap.fault is not None and "UDP receive" in snap.fault["reason"]
    with pytest.raises(RigFaulted, match="recover first"):
        rig.apply_action([0.01, 0, 0, 0, 0, 0], token=op(rig))
    with pytest.raises(RobotError, match="could not reach the Panda"):
        rig.recover(token=op(rig))  # the cable is still out: still faulted
    assert rig.wait_ticks(1).fault is not None
    arm.replug()
    rig.wait_ticks(2)
    assert arm.controller is None  # nothing restarted the arm on its own
    rig.recover(token=op(rig))
    snap = rig.wait_ticks(1)
    assert snap.fault is None and isinstance(
        arm.controller, fake_panda_py.controllers.CartesianImpedance
    )
    rig.apply_action([0.01, 0, 0, 0, 0, 0], token=op(rig))


def test_a_reflex_is_not_recovered_behind_the_operators_back(rig: Rig, arm: FakeArm) -> None:
    arm.reflex("cartesian_reflex")
    snap = rig.wait_ticks(2)
    assert snap.fault is not None and "reflex" in snap.fault["reason"]
    rig.wait_ticks(2)  # the rig held the arm: panda-python would have recovered on a start
    assert arm.mode == fake_panda_py.libfranka.RobotMode.kReflex and arm.recoveries == 0
    rig.recover(token=op(rig))
    assert arm.recoveries == 1 and rig.wait_ticks(1).fault is None


def test_sts_mode_switches_the_leds(rig: Rig) -> None:
    led = fake_serial.PORTS[LED_PORT]
    rig.set_sts_mode("visual", token=op(rig))
    assert led.mode == "visual" and led.received[-1] == "V"
    rig.set_sts_mode("tactile", token=op(rig))
    assert led.mode == "tactile"


def test_the_teach_program_records_a_demo_guided_by_hand(rigfile: RigFile, store) -> None:
    from backend import store as st
    from backend.workflows.teach import teach_program

    config = RigConfig(speed=5.0, lease_ttl_s=5.0, limits=rigfile.safety_limits(), sts=rigfile.sts)
    with Rig(lambda: PandaRobot(rigfile), config, store=store) as rig:
        arm = fake_panda_py.ARMS[HOST]
        _TOKENS[id(rig)] = rig.lease.acquire("op").token
        rig.reset("FlatHandleOpen", token=op(rig))
        stop = {"now": False}
        run = rig.run_program(
            teach_program, "FlatHandleOpen", stop=lambda: stop["now"], token=op(rig), name="teach"
        )
        rig.wait_ticks(2)
        assert arm.controller == "teaching"  # the program put the arm in freedrive
        for _ in range(6):
            arm.push([0.0, 0.005, 0.0])
            rig.wait_ticks(1)
        stop["now"] = True
        run.wait(30)
        result = run.result
        assert run.status == "succeeded" and result.episode_id is not None
        assert result.outcome == "unknown"  # hardware: the operator decides
        episode = st.get_episode(store, episode_id=result.episode_id)
        steps = st.get_steps(store, episode_id=episode.id)
        assert episode.kind == "raw" and episode.status == "complete" and len(steps) >= 4
        assert steps[-1].measured_pose[1] - steps[0].measured_pose[1] > 0.01
        assert isinstance(arm.controller, fake_panda_py.controllers.CartesianImpedance)
