"""Tasks, success checks, the scripted demonstrator, plain replays and the env."""

from __future__ import annotations

import numpy as np
import pytest

from sim.demonstrator import DemoConfig, ScriptedDemonstrator
from sim.env import StsEnv
from sim.errors import ActionError
from sim.tasks import CLOSED_ANGLE, MAX_STEPS, OPEN_ANGLE, TASKS, EpisodeJudge, get_task, judge
from sim.twin import Twin


def replay_poses(twin: Twin, task: str, start_q, poses) -> list[dict]:
    """Command ``poses`` ((3,) m, (4,) wxyz, world) one per step from ``start_q``, the
    plain stiff-arm replay (no force matching); the per-step ground truth."""
    twin.reset_to_joints(start_q, task=task)
    verdicts = EpisodeJudge(get_task(task))
    for i, (pos, quat) in enumerate(poses[:MAX_STEPS]):
        twin.set_desired_pose(pos, quat)
        twin.step_control()
        last = i == len(poses) - 1 or i == MAX_STEPS - 1
        if verdicts.add(twin.ground_truth(), final=last).done:
            break
    return verdicts.history


def mean_normal_force(history: list[dict], mask: list[bool] | None = None) -> float:
    """Mean pressing force (N, -F_z on the membrane, tool frame) over the steps in handle
    contact (or over ``mask``)."""
    vals = [
        -float(h["wrench"][2])
        for k, h in enumerate(history)
        if (h["handle_contact"] if mask is None else (k < len(mask) and mask[k]))
    ]
    return float(np.mean(vals)) if vals else 0.0


@pytest.mark.parametrize("task", list(TASKS))
def test_scripted_demo_succeeds_and_the_check_fires(demos, task):
    result = demos[task]
    assert result.outcome.success, result.outcome.reason
    truth = [s.truth for s in result.steps]
    assert any(t["handle_contact"] for t in truth)
    angle = truth[-1]["door_angle"]
    assert angle >= OPEN_ANGLE if get_task(task).goal == "open" else angle <= CLOSED_ANGLE


@pytest.mark.parametrize("task", [t for t in TASKS if t.endswith("Open")])
def test_open_check_does_not_fire_when_the_finger_slips(twin: Twin, task):
    # a hand that cannot press harder than 1 N, however hard it pulls
    weak = ScriptedDemonstrator(twin, DemoConfig(press_force=1.0, press_force_max=1.0))
    result = weak.run(task, 1)
    assert not result.outcome.success
    assert "open" in result.outcome.reason or "slipped" in result.outcome.reason


@pytest.mark.parametrize("task", [t for t in TASKS if t.endswith("Close")])
def test_close_check_does_not_fire_on_a_slam(twin: Twin, task):
    """Let go of the door inside the spring's region: the hinge spring slams it shut."""
    spec = get_task(task)
    twin.reset(task, 0)
    twin.doors.set_angle(spec.door, 0.3)
    history = []
    for _ in range(30):
        twin.step_control()
        t = twin.ground_truth()
        history.append({**t, "contact": t["handle_contact"]})
        verdict = judge(spec, history, final=False)
        if verdict.done:
            break
    assert verdict.done and not verdict.success
    assert "slam" in verdict.reason


@pytest.mark.parametrize("task", list(TASKS))
def test_plain_replay_reproduces_clearly_less_contact_force(twin: Twin, demos, task):
    """The stiff arm commanded to the demo's measured poses presses far less than the
    human did: the gel (3 kN/m) is much stiffer than the controller (750 N/m)."""
    demo = demos[task]
    mask = [s.truth["handle_contact"] for s in demo.steps]
    poses = [(s.tool_pos, s.tool_quat) for s in demo.steps]
    history = replay_poses(twin, task, demo.start_q, poses)
    demo_force = mean_normal_force([s.truth for s in demo.steps])
    replay_force = mean_normal_force(history, mask)
    assert demo_force > 5.0
    assert replay_force < 0.6 * demo_force, (replay_force, demo_force)


def test_replay_starts_at_the_demo_start_joints(twin: Twin, demos):
    demo = demos["GlassKnobOpen"]
    twin.reset("FlatHandleClose", 7)  # somewhere else entirely
    twin.reset_to_joints(demo.start_q, task="GlassKnobOpen")
    np.testing.assert_allclose(twin.q(), demo.start_q, atol=1e-12)


def test_env_reset_step_and_automatic_success(twin: Twin):
    env = StsEnv("GlassKnobOpen", twin=twin, render=False)
    obs, info = env.reset(seed=3)
    np.testing.assert_allclose(obs["rel_pose"], [0, 0, 0, 1, 0, 0, 0], atol=1e-9)
    assert "truth" in info and "wrist_rgb" not in obs
    obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 0.01, 0, 0, 0, 1.0]))
    assert obs["sts_mode"] == "tactile" and reward == 0.0 and not terminated and not truncated
    assert obs["rel_pose"][2] > 0.003  # moved along the tool z
    with pytest.raises(ActionError):
        env.step(np.array([np.nan] * 7))
    steps = 1
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(np.zeros(7))
        steps += 1
    assert truncated and steps == 120 and not info["outcome"].success


def test_env_renders_both_cameras(twin: Twin):
    env = StsEnv("FlatHandleOpen", twin=twin, render=True)
    obs, _ = env.reset(seed=0)
    assert obs["wrist_rgb"].shape == (120, 212, 3)
    assert obs["sts_rgb"].shape == (120, 212, 3)


def test_an_early_end_says_where_the_finger_stood():
    judge = EpisodeJudge(get_task("GlassKnobOpen"))
    truth = {"door_angle": 0.0, "max_closing_speed": 0.0}
    assert judge.contact_story() == "the finger never touched the handle"
    for contact in (False, True, True):
        judge.add({**truth, "handle_contact": contact}, final=False)
    assert judge.contact_story() == "the finger was on the handle"
    judge.add({**truth, "handle_contact": False}, final=False)
    assert judge.contact_story() == "the finger had left the handle 1 step before"
    for _ in range(25):
        judge.add({**truth, "handle_contact": False}, final=False)
    assert judge.contact_story() == "the finger had left the handle 26 steps before"
