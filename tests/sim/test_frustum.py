"""Leaving out what a camera cannot see changes no pixel of the STS or wrist images,
and the STS camera, looking out of the fingertip, does leave the arm out."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import sim.frustum as frustum
from sim.twin import Twin


def _draw_all(model, data, cam, aspect) -> np.ndarray:
    return np.zeros(model.ngeom, bool)


@pytest.mark.parametrize("task", ["GlassKnobOpen", "FlatHandleClose"])
def test_frames_are_bit_identical_with_and_without_culling(twin: Twin, task: str, monkeypatch):
    twin.reset(task, 3)
    view = twin.sts.view
    rng = np.random.default_rng(0)
    culled = []
    for _ in range(12):
        # wander the arm so that geoms cross the frustum's sides
        twin.data.qpos[:7] += rng.normal(0.0, 0.02, 7)
        mujoco.mj_forward(twin.model, twin.data)
        with monkeypatch.context() as m:
            m.setattr(frustum, "outside", _draw_all)
            view._render(twin.data)
            sts_full, wrist_full = view.buffer.copy(), twin.render_wrist()
        view._render(twin.data)
        culled.append(view.culled)
        assert np.array_equal(view.buffer, sts_full)
        assert np.array_equal(twin.render_wrist(), wrist_full)
    assert min(culled) > 0
    groups = twin.model.geom_group.copy()
    view._render(twin.data)
    assert np.array_equal(twin.model.geom_group, groups)  # the groups are put back


def test_the_sts_camera_leaves_the_arm_out(twin: Twin):
    twin.reset("GlassKnobOpen", 0)
    view = twin.sts.view
    scene = view.renderer.scene
    mujoco.mjv_updateScene(
        twin.model, twin.data, view.option, None, view.camera, mujoco.mjtCatBit.mjCAT_ALL, scene
    )
    cam = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
    out = frustum.outside(twin.model, twin.data, cam, 212 / 120)
    m = twin.model
    link1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link1")
    knob = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "glass_knob")
    assert out[m.geom_bodyid == link1].all()
    assert not out[knob]
