"""Properties of the sensor model's parts (no rendering): Winkler solve, pinhole camera."""

from __future__ import annotations

import numpy as np
import pytest

from sim.sts.config import StsSimConfig
from sim.sts.deformation import winkler_depth
from sim.sts.geometry import SensorGeometry


@pytest.mark.parametrize("force", [0.1, 1.0, 7.5])
def test_winkler_indented_volume_is_force_over_modulus(force):
    rng = np.random.default_rng(0)
    gap = rng.uniform(-0.001, 0.004, 300)
    gap[:20] = np.inf  # rays that see nothing take no part
    modulus, area = 1.2e7, 1e-6
    d = winkler_depth(gap, force, modulus, area)
    w = np.maximum(d - gap[np.isfinite(gap)], 0.0)
    assert modulus * area * w.sum() == pytest.approx(force, rel=1e-9)


def test_winkler_nothing_indents_without_force_or_object():
    assert winkler_depth(np.array([0.0, 0.001]), 0.0, 1e7, 1e-6) == -np.inf
    assert winkler_depth(np.full(4, np.inf), 3.0, 1e7, 1e-6) == -np.inf


def test_camera_sees_the_membrane_with_the_model_intrinsics(sphere_bench):
    cfg = StsSimConfig()
    geo = SensorGeometry.from_model(sphere_bench.model, cfg)
    fovy = float(sphere_bench.model.cam_fovy[geo.camera_id])
    assert geo.focal_px == pytest.approx(60 / np.tan(np.radians(fovy) / 2))
    assert geo.standoff_m == pytest.approx(0.0305, abs=1e-6)  # camera 30.5 mm behind
    px = np.array([[0.0, 0.0], [105.5, 59.5], [211.0, 119.0], [30.2, 88.8]])
    on_membrane = geo.unproject_to_membrane(px)
    assert np.allclose(on_membrane[:, 2], 0.0)
    back, depth = geo.project(on_membrane)
    assert np.allclose(depth, geo.standoff_m)
    assert np.allclose(back, px)
    # image x = tool +x, image rows down = tool +y
    assert on_membrane[2, 0] > 0 and on_membrane[2, 1] > 0
    # a point pushed toward the camera looks further from the image centre
    closer, _ = geo.project(on_membrane[3:] + np.array([0.0, 0.0, -0.003]))
    assert np.linalg.norm(closer - [105.5, 59.5]) > np.linalg.norm(px[3] - [105.5, 59.5])


def test_rays_skip_the_robot_itself(sphere_bench):
    geo = SensorGeometry.from_model(sphere_bench.model, StsSimConfig())
    mask = geo.ray_geomgroup(sphere_bench.model)
    assert mask[0] == 1  # the scene's objects
    for g in geo.robot_groups(sphere_bench.model):
        assert mask[g] == 0
