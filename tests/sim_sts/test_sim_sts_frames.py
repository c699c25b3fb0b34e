"""What the simulated STS shows: modes, the scene through the membrane, ground truth."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from contact_bench import OBJECT_GEOM

from backend.sts.markers import MarkerDetector, grid_regularity
from backend.sts.processor import StsProcessor
from sim.configs import ConfigError
from sim.sts.config import StsSimConfig
from sim.sts.simulator import StsSimulator


def looks_tactile(image: np.ndarray) -> bool:
    """A lit dot grid: many markers on a regular grid (what the pipeline accepts)."""
    markers = MarkerDetector(StsProcessor().config).detect(image)
    return len(markers) >= 150 and grid_regularity(markers) > 0.8


def test_frames_are_rgb_uint8_of_the_sensor_size(press):
    for mode in ("tactile", "visual"):
        img = press.sensor.render(press.bench.data, mode)
        assert img.shape == (120, 212, 3) and img.dtype == np.uint8


def test_tactile_frame_is_a_blue_lit_membrane_with_bright_cyan_dots_and_led_ring(press):
    img = press.sensor.render(press.bench.data, "tactile").astype(float)
    dots = np.rint(press.sensor.dots_rest_px).astype(int)
    on_dots = img[dots[:, 1], dots[:, 0]].mean(axis=0)
    between = img[dots[:, 1], dots[:, 0] + 5].mean(axis=0)  # half a pitch to the side
    assert between[2] > between[1] > between[0]  # blue-lit
    assert on_dots[1] > between[1] + 100 and on_dots[1] > 180  # dots: high green
    assert img[0, 106].mean() > img[5, 106].mean() + 30  # LED ring bright at the border


def test_mode_change_shows_at_the_next_frame(press):
    s, d = press.sensor, press.bench.data
    assert looks_tactile(s.render(d, "tactile"))
    assert not looks_tactile(s.render(d, "visual"))
    assert s.ground_truth()["mode"] == "visual"
    assert looks_tactile(s.render(d, "tactile"))


def test_mode_change_one_frame_late_with_latency_setting(make_sensor):
    p = make_sensor(mode_latency_frames=1)
    s, d = p.sensor, p.bench.data
    assert looks_tactile(s.render(d, "tactile"))
    assert looks_tactile(s.render(d, "visual"))  # the LED link is a frame late
    assert s.ground_truth()["mode"] == "tactile"
    assert s.ground_truth()["requested_mode"] == "visual"
    assert not looks_tactile(s.render(d, "visual"))
    assert not looks_tactile(s.render(d, "tactile"))  # still dark this frame
    assert looks_tactile(s.render(d, "tactile"))


def test_pipeline_waits_through_visual_frames_then_references_tactile(press):
    s, d = press.sensor, press.bench.data
    proc = StsProcessor()
    assert not proc.process(s.render(d, "visual")).has_reference
    reading = proc.process(s.render(d, "tactile"))
    assert reading.new_reference and reading.n_markers >= 190


def test_visual_mode_shows_the_knob_and_tactile_only_faintly(press):
    """Moving the knob out of view changes the visual frame a lot, the tactile one little."""
    m, d = press.bench.model, press.bench.data
    gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_GEOM)
    s = press.sensor
    with_knob = {mode: s.render(d, mode).astype(float) for mode in ("visual", "tactile")}
    s.render(d, "visual")
    saved = m.geom_pos[gid].copy()
    try:
        m.geom_pos[gid] = saved + np.array([0.0, 0.0, 5.0])  # far away
        mujoco.mj_forward(m, d)
        without = {mode: s.render(d, mode).astype(float) for mode in ("visual", "tactile")}
    finally:
        m.geom_pos[gid] = saved
        mujoco.mj_forward(m, d)
    vis = np.abs(with_knob["visual"] - without["visual"]).mean()
    tac = np.abs(with_knob["tactile"] - without["tactile"]).mean()
    assert vis > 30  # grey levels: the knob is a distinct blob
    centre = with_knob["visual"][40:80, 80:130].mean()
    corner = without["visual"][40:80, 80:130].mean()
    assert abs(centre - corner) > 30
    assert 0.3 < tac < 0.15 * vis  # faint, but there


def test_ground_truth_describes_the_press(press):
    press.press(0.010)
    gt = press.sensor.ground_truth()
    cfg = press.sensor.config
    assert gt["indentation"].shape == (cfg.ray_rows, cfg.ray_cols)
    assert gt["footprint"].any() and not gt["footprint"].all()  # a round knob: a patch
    assert gt["indentation_depth"] > 0.001
    assert np.linalg.norm(gt["contact_centre"][:2]) < 0.002  # knob on the tool axis
    assert gt["normal_force"] == pytest.approx(press.bench.k_e_tool()[2], rel=0.05)
    disp = gt["dots_displacement_m"]
    assert disp.shape == (len(gt["dots_rest_px"]), 3)
    assert disp[:, 2].min() < -0.001 and disp[:, 2].max() <= 0.0  # toward the camera
    # spacing seen by the pinhole grows where the membrane comes toward the camera
    rest, now = gt["dots_rest_px"], gt["dots_px"]
    centre = np.argmin(np.linalg.norm(rest - rest.mean(0), axis=1))
    far = np.argmax(np.linalg.norm(rest - rest.mean(0), axis=1))
    assert np.linalg.norm(now[centre] - now[centre + 1]) > np.linalg.norm(
        rest[centre] - rest[centre + 1]
    )
    assert np.allclose(now[far], rest[far], atol=0.05)


def test_forces_from_pad_springs_agree_with_the_solver_at_rest(press, make_sensor):
    press.press(0.010)
    solver = press.sensor.wrench(press.bench.data)
    pad = StsSimulator(
        press.bench.model, None, StsSimConfig(force_source="pad", tactile_scene_alpha=0.0)
    ).wrench(press.bench.data)
    assert pad.normal == pytest.approx(solver.normal, rel=0.05)


def test_bad_mode_and_config_are_refused_with_the_valid_choices(press):
    with pytest.raises(ConfigError, match="visual, tactile"):
        press.sensor.render(press.bench.data, "infrared")
    with pytest.raises(ConfigError, match="mode_latency_frames"):
        StsSimConfig(mode_latency_frames=-1)
    with pytest.raises(ConfigError, match="does not fit"):
        StsSimConfig(dot_cols=40)
    no_gl = StsSimulator(press.bench.model, None)
    assert no_gl.render(press.bench.data, "tactile").shape == (120, 212, 3)
    with pytest.raises(ConfigError, match="renderer"):
        no_gl.render(press.bench.data, "visual")


def test_dots_that_did_not_move_are_not_drawn_again_and_moved_ones_are():
    """The coverage mask is kept while the discs are the same to cv2's 1/16 px: a still
    finger's frames cost no redraw, and a dot that moved is drawn where it now is."""
    from sim.sts.drawing import FrameDrawer

    cfg = StsSimConfig.matched_to_real()
    drawer, fresh = FrameDrawer(cfg), FrameDrawer(cfg)
    rng = np.random.default_rng(3)
    dots = rng.uniform([10, 10], [200, 110], (150, 2))
    radii = np.full(150, 2.7)
    first = drawer.coverage(dots, radii)
    assert drawer.coverage(dots.copy(), radii.copy()) is first  # same discs: no redraw
    assert not first.flags.writeable  # a caller cannot spoil the kept mask
    moved = dots.copy()
    moved[7] += (1 / 16, 0)  # one dot, by cv2's smallest step
    again = drawer.coverage(moved, radii)
    assert again is not first
    assert np.array_equal(again, fresh.coverage(moved, radii))
    assert not np.array_equal(again, first)
    # whole frames come out as a drawer that draws every time makes them
    for mode in ("tactile", "visual"):
        drawer.reseed(1)
        fresh.reseed(1)
        scene = np.full((cfg.height, cfg.width, 3), 90, np.uint8)
        for d in (dots, dots, moved, moved, dots):
            fresh._drawn = None  # forget: draw from scratch
            if mode == "tactile":
                a, b = drawer.tactile(d, radii, scene), fresh.tactile(d, radii, scene)
            else:
                a, b = drawer.visual(scene, d, radii), fresh.visual(scene, d, radii)
            assert np.array_equal(a, b)
