"""MarkerTracker and SpacingDepth on exact marker positions (no image in between)."""

from __future__ import annotations

import numpy as np

from backend.sts.config import StsConfig
from backend.sts.depth import SpacingDepth
from backend.sts.tracker import MarkerTracker, patch_displacement


def grid(cols=20, rows=10, pitch=10.0):
    gx, gy = np.meshgrid(15 + pitch * np.arange(cols), 15 + pitch * np.arange(rows))
    return np.column_stack((gx.ravel(), gy.ravel()))


def test_a_glitching_marker_is_replaced_by_its_neighbours_mean():
    ref = grid()
    tracker = MarkerTracker(ref, StsConfig(lowpass_new=1.0))
    moved = ref + np.array([3.0, 0.0])
    moved[57] += np.array([0.0, 4.0])  # a detection glitch on one dot
    step = tracker.step(moved)
    assert not step.deadband_reset and step.outliers >= 1
    assert np.allclose(step.displacement[57], [3.0, 0.0], atol=1e-9)
    assert np.allclose(np.delete(step.displacement, 57, axis=0), [3.0, 0.0])


def test_the_patch_signal_sees_a_patch_moving_together_but_not_a_lone_glitch():
    ref = grid()
    tracker = MarkerTracker(ref, StsConfig())
    glitch = ref.copy()
    glitch[57] += np.array([0.0, 4.0])  # one dot misdetected 4 px away
    assert tracker.step(glitch).patch_px == 0.0  # (and the frame is in the dead-band)
    touch = ref.copy()
    under = np.linalg.norm(ref - ref[57], axis=1) < 25.0  # the dots under a small touch
    touch[under] += np.array([1.5, -0.5])
    step = MarkerTracker(ref, StsConfig()).step(touch)
    assert step.deadband_reset  # too little motion over the membrane for F~ ...
    assert abs(step.patch_px - np.hypot(1.5, 0.5)) < 1e-9  # ... but the patch moved
    # a patch with fewer than half its members matched does not count
    hit = np.zeros(len(ref), dtype=bool)
    hit[57] = True
    assert patch_displacement(touch - ref, hit, tracker.patches) == 0.0


def test_unseen_markers_follow_their_neighbours_and_low_pass_blends_new_and_old():
    ref = grid()
    tracker = MarkerTracker(ref, StsConfig())
    shift = np.array([2.0, 1.0])
    moved = ref + shift
    first = tracker.step(moved[10:])  # ten dots of the top row not seen this frame
    assert not first.matched[:10].any() and first.matched[10:].all()
    assert np.allclose(first.displacement[10:], 0.7 * shift)  # seen dots are not dragged back
    assert np.allclose(first.displacement[:10], 0.7 * shift)  # unseen ones take the neighbours'
    second = tracker.step(moved)
    assert np.allclose(second.displacement, (0.7 + 0.3 * 0.7) * shift)


def test_spacing_depth_of_a_uniform_magnification_is_one_minus_the_inverse():
    ref = grid()
    depth = SpacingDepth(ref)
    centre = ref.mean(axis=0)
    for scale in (1.02, 1.05, 1.1):
        got = depth.depth(centre + (ref - centre) * scale)
        assert np.allclose(got, 1.0 - 1.0 / scale)
    assert np.allclose(depth.depth(centre + (ref - centre) * 0.9), 0.0)  # pulled away: clipped
    assert np.allclose(depth.depth(ref + np.array([4.0, -2.0])), 0.0)  # a shift is no depth


def test_spacing_depth_ignores_shear_and_a_missing_dot_but_sees_a_local_press():
    ref = grid()
    depth = SpacingDepth(ref)
    rows = ref.copy()
    rows[:, 0] += 0.3 * (ref[:, 1] - ref[:, 1].mean())  # rows sliding past each other
    sheared = depth.depth(rows)
    assert np.allclose(sheared[(ref[:, 0] > 40) & (ref[:, 0] < 180)], 0.0, atol=1e-9)
    assert sheared.max() < 0.03  # the grid's ends lose a row neighbour: a little
    centre = ref.mean(axis=0)
    trailing = ref.copy()  # a patch pulled along x: its trailing side stretches along x only
    side = (ref[:, 0] > centre[0] - 40) & (ref[:, 0] < centre[0])
    trailing[side, 0] += 0.4 * (ref[side, 0] - (centre[0] - 40))
    trailing[ref[:, 0] >= centre[0], 0] += 16.0
    inner_rows = (ref[:, 1] > 20) & (ref[:, 1] < 100)  # edge rows have one vertical neighbour
    assert np.allclose(depth.depth(trailing)[inner_rows], 0.0, atol=1e-9)
    assert np.allclose(depth.depth(np.delete(ref, 57, axis=0)), 0.0)  # one dot not detected
    pressed = ref.copy()  # a local press magnifies a patch of dots in every direction
    r = np.linalg.norm(ref - centre, axis=1)
    near = r < 25
    pressed[near] = centre + (ref[near] - centre) * 1.2
    got = depth.depth(pressed)
    assert got[near & (r < 12)].min() > 0.1
    assert np.allclose(got[r > 45], 0.0)


def test_a_slide_faster_than_the_tracking_window_leaves_the_depth_alone():
    ref = grid()
    depth = SpacingDepth(ref)
    centre = ref.mean(axis=0)
    pressed = centre + (ref - centre) * 1.1
    slid = pressed + np.array([23.0, 0.0])  # more than two pitches in one frame
    inside = np.linalg.norm(ref - centre, axis=1) < 60
    assert np.allclose(depth.depth(slid)[inside], depth.depth(pressed)[inside])
