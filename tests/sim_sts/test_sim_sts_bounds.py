"""The sensor model is total: however hard or small the contact, the frame is valid.

The gel is bounded by its thickness (it stiffens as it bottoms out), no dot reaches the
camera, nothing non-finite reaches the drawing, and the ground truth says where the
model saturated.
"""

from __future__ import annotations

import numpy as np
import pytest

from backend.sts.processor import StsProcessor
from sim.env import StsEnv
from sim.sts.deformation import KNEE, bounded_winkler_depth, foundation_load, winkler_depth
from sim.sts.forces import PadWrench
from sim.transforms import quat_to_mat


def _valid_frame(img: np.ndarray, shape=(120, 212, 3)) -> None:
    assert img.dtype == np.uint8 and img.shape == shape
    assert 10 < float(img.mean()) < 245  # a lit membrane, not a blank or burnt frame


def _bounded(sensor, deform) -> None:
    model = sensor.deformation_model
    assert np.all(np.isfinite(deform.dots_px)) and np.all(np.isfinite(deform.dots_m))
    assert deform.depth < model.thickness
    assert np.all(-deform.dots_m[:, 2] < model.thickness)
    r = deform.dots_radius_px
    assert np.all(np.isfinite(r)) and np.all(r >= sensor.config.dot_radius_px)
    # no dot nearer the camera than the standoff less the gel: radii stay bounded
    standoff = sensor.geometry.standoff_m
    assert np.all(r <= sensor.config.dot_radius_px * standoff / (standoff - model.thickness))


def test_finger_driven_into_the_knob_far_past_the_gel_gives_valid_saturated_frames():
    """The policy's way of pressing: the carrot runs 5 cm a step into the knob, far past
    the gel's 6 mm, and the finger hits it at speed."""
    env = StsEnv("GlassKnobOpen")
    twin = env.twin
    processor = StsProcessor()
    rng = np.random.default_rng(1)
    try:
        env.reset(seed=1, options={"sts_mode": "tactile"})
        saturated = []
        for _ in range(8):
            point, press = twin.doors.contact_point("knob")
            pos, quat = twin.tool_pose()
            toward = quat_to_mat(quat).T @ (point + 0.05 * press + rng.normal(0, 0.01, 3) - pos)
            action = np.zeros(7)
            action[:3] = 0.05 * toward / np.linalg.norm(toward)
            action[3:6] = rng.normal(0.0, 0.05, 3)
            action[6] = 1.0
            obs, *_ = env.step(action)
            _valid_frame(obs["sts_rgb"])
            truth = twin.sts.ground_truth()
            _bounded(twin.sts, twin.sts._last["deform"])
            assert truth["saturated"] == bool(truth["saturation"])
            saturated.append(truth["saturation"])
            reading = processor.process(obs["sts_rgb"])
            assert np.all(np.isfinite(reading.wrench))
        desired, _ = twin.desired_pose()
        assert np.linalg.norm(desired - twin.tool_pose()[0]) > 0.05  # commanded far inside
        assert any("indentation" in s for s in saturated), saturated
    finally:
        env.close()


@pytest.mark.parametrize("away_m", [0.0, 0.05])
def test_no_force_on_any_footprint_brings_a_dot_to_the_camera(press, away_m):
    """Forces from a touch to far beyond anything physical, huge shear and twist, and
    non-finite readings: finite dots in front of the camera, a valid frame, the bound
    that acted named. ``away_m`` 0.05 leaves the rays nothing to see (rim contact)."""
    bench, sensor = press.bench, press.sensor
    bench.move_to(np.array([0.0, 0.0, -away_m, 0.0, 0.0, 0.0]))
    press.frames(3)
    model = sensor.deformation_model
    for fn in (1e-3, 1.0, 30.0, 1e3, 1e6, np.inf, np.nan):
        for shear, tz in ((0.0, 0.0), (1e6, 1e3), (np.nan, np.nan)):
            wrench = PadWrench(
                np.array([shear, -shear, -fn]), tz, tz, np.array([0.004, -0.003, 0.0]), 1.0, 1
            )
            deform = model.solve(bench.data, wrench)
            _bounded(sensor, deform)
            img = sensor.drawer.tactile(
                deform.dots_px, deform.dots_radius_px, None, deform.indentation
            )
            _valid_frame(img)
            if not np.isfinite(fn) or not np.isfinite(shear):
                assert "force" in deform.saturated
            elif fn >= 1e3:
                assert "indentation" in deform.saturated
            if np.isfinite(fn) and fn >= 30 and shear == 1e6:
                assert {"shear", "twist"} <= set(deform.saturated)
            if fn <= 1.0 and shear == 0.0:
                assert deform.saturated == ()  # a light touch is the linear gel


def test_drawing_skips_dots_it_cannot_draw(press):
    drawer = press.sensor.drawer
    dots = np.array([[50.0, 50.0], [np.nan, 3.0], [1e12, 5.0], [-40.0, 60.0], [100.0, 60.0]])
    radii = np.array([3.0, 3.0, 3.0, 3.0, -2.0])
    cov = drawer.coverage(dots, radii)
    assert cov[50, 50] == pytest.approx(1.0)
    assert np.array_equal(cov, drawer.coverage(dots[:1], radii[:1]))  # only the drawable one


def test_the_gel_balances_any_force_below_its_thickness_and_stiffens_as_it_bottoms_out():
    rng = np.random.default_rng(0)
    modulus, area, thickness = 1.2e7, 1e-6, 0.006
    for cells in (1, 3, 300):  # a point, an edge, a broad contact
        gap = rng.uniform(-0.002, 0.004, cells)
        depths, forces = [], np.geomspace(1e-2, 1e6, 40)
        for force in forces:
            d, saturated = bounded_winkler_depth(gap, force, modulus, area, thickness)
            w = np.maximum(d - gap, 0.0)
            assert w.max() < thickness
            carried = modulus * area * foundation_load(w, thickness).sum()
            assert carried == pytest.approx(force, rel=1e-6)
            linear = winkler_depth(gap, force, modulus, area)
            assert saturated == (linear - gap.min() > KNEE * thickness)
            if not saturated:
                assert d == linear  # the linear gel is untouched below the knee
            depths.append(d)
        # deeper with more force, ever stiffer near the bottom: equal force ratios buy
        # less and less depth
        steps = np.diff(depths)
        assert np.all(steps >= 0)
        assert steps[-1] < 1e-3 * steps[np.argmax(steps)]
