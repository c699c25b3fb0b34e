"""Every scene compiles and steps without MuJoCo warnings; seeds and task names behave."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim import scene
from sim.errors import UnknownTaskError
from sim.tasks import TASKS, get_task
from sim.twin import Twin


@pytest.mark.parametrize(
    "path", [scene.SCENE_XML, scene.ROBOT_XML, scene.CABINET_XML], ids=lambda p: p.name
)
def test_scene_compiles_and_steps_one_second_without_warnings(path):
    model = scene.load_model(path)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))
    assert not any(data.warning[i].number for i in range(len(data.warning))), [
        (mujoco.mjtWarning(i).name, data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number
    ]


def test_scene_has_the_published_limits_and_fast_cameras():
    model = scene.load_model()
    lo, hi = model.jnt_range[:7, 0], model.jnt_range[:7, 1]
    np.testing.assert_allclose(hi[[0, 2, 4, 6]], 2.8973)
    np.testing.assert_allclose(
        [lo[1], hi[1], lo[3], hi[3], lo[5], hi[5]],
        [-1.7628, 1.7628, -3.0718, -0.0698, -0.0175, 3.7525],
    )
    np.testing.assert_allclose(model.actuator_ctrlrange[:, 1], [87, 87, 87, 87, 12, 12, 12])
    assert model.opt.timestep <= 0.002
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.noslip_iterations > 0
    assert model.vis.quality.offsamples == 0 and model.vis.quality.shadowsize == 0
    for cam in (scene.WRIST_CAMERA, scene.STS_CAMERA):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0
    assert model.nkey and model.key(0).name == "home"


def test_wrist_camera_renders_212_by_120_and_sees_the_handle(twin: Twin):
    twin.reset("GlassKnobOpen", 0)
    img = twin.render_wrist()
    assert img.shape == (120, 212, 3) and img.dtype == np.uint8
    assert img.std() > 10  # a scene, not a blank frame


def test_same_seed_same_start_pose_and_seeds_differ(twin: Twin):
    poses = []
    for seed in (4, 4, 5):
        twin.reset("FlatHandleOpen", seed)
        poses.append(np.concatenate([*twin.tool_pose(), twin.q()]))
    np.testing.assert_allclose(poses[0], poses[1], atol=1e-9)
    assert np.linalg.norm(poses[0][:3] - poses[2][:3]) > 1e-4


def test_start_randomisation_stays_in_the_cube_and_yaw_range(twin: Twin):
    from sim.transforms import quat_error_local, quat_to_mat

    spec = get_task("GlassKnobClose")
    twin.reset(spec.name, 0)
    twin.reset_to_joints(twin.q(), task=spec.name)
    nominal_pos, nominal_quat = twin.nominal_start_pose(spec)
    for seed in range(8):
        twin.reset(spec.name, seed)
        pos, quat = twin.tool_pose()
        offset = quat_to_mat(nominal_quat).T @ (pos - nominal_pos)
        rot = quat_error_local(quat, nominal_quat)
        assert np.all(np.abs(offset) <= 0.015 + 2e-4)
        assert abs(rot[2]) <= 0.15 + 2e-3 and np.linalg.norm(rot[:2]) < 2e-3


def test_unknown_task_lists_the_valid_ones(twin: Twin):
    with pytest.raises(UnknownTaskError) as err:
        twin.reset("GlassKnobSmash", 0)
    for name in TASKS:
        assert name in str(err.value)
