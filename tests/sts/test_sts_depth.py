"""F~z from the dots' spacing and size: the size depth reads a known magnification, the
reference keeps its blob areas, and a reference without them reads the spacing alone."""

from __future__ import annotations

import numpy as np
import pytest

from backend.sts.depth import AreaDepth, SpacingDepth
from backend.sts.markers import MarkerDetector
from backend.sts.processor import FZ_ESTIMATE, FZ_SPACING, StsProcessor
from tests.fakes.sts_images import indent, magnification


def test_the_size_depth_reads_a_known_magnification_where_the_dots_grew(sensor):
    det = MarkerDetector(StsProcessor().config)
    grid = sensor.grid()
    ref, ref_areas = det.detect_blobs(det.prepare(sensor.tactile()))
    scale = np.ones(len(grid))
    centre = np.array(sensor.centre)
    grown = np.linalg.norm(grid - centre, axis=1) < 25.0
    scale[grown] = 1.25  # these dots seen 1.25x larger, in place
    pts, areas = det.detect_blobs(det.prepare(sensor.tactile(grid, scale)))
    spacing = SpacingDepth(ref)
    depth = AreaDepth(ref, ref_areas, spacing.sample_radius).depth(pts, areas)
    near = np.linalg.norm(ref - centre, axis=1)
    inner, outer = depth[near < 15.0], depth[near > 40.0]
    # 1 - sqrt(A0 / A) = 1 - 1 / 1.25 = 0.2 for the discs as drawn; the thresholded
    # blob adds a rim of about a pixel of blur to either size, which lowers the ratio
    assert 0.1 < np.median(inner) < 0.22
    assert np.median(outer) < 0.02
    # the dots did not move apart, so their spacing reads almost nothing
    assert np.median(spacing.depth(pts)[near < 15.0]) < 0.05


def test_a_press_reads_from_spacing_and_size_and_a_positions_only_reference_from_spacing(
    sensor,
):
    full = StsProcessor(reference=sensor.tactile())
    assert full.fz_estimate == FZ_ESTIMATE
    stored = full.reference_markers
    assert stored is not None and stored.shape[1] == 3 and np.all(stored[:, 2] > 0)
    positions = StsProcessor()
    positions.reset(stored[:, :2])  # as stored before the areas were
    assert positions.fz_estimate == FZ_SPACING
    grid = sensor.grid()
    centre = (sensor.centre[0] + 40.0, sensor.centre[1] - 10.0)
    frame = sensor.tactile(
        indent(grid, centre, 30.0, 0.25, sensor.principal),
        magnification(grid, centre, 30.0, 0.25),
    )
    for _ in range(3):
        a, b = full.process(frame), positions.process(frame)
    assert a.wrench[2] > 0 and b.wrench[2] > 0
    spacing, size = b.depth.mean(), a.depth_area.mean()
    assert a.wrench[2] == pytest.approx(np.sqrt(spacing * size))
    assert b.wrench[2] == pytest.approx(spacing) and np.all(b.depth_area == 0)
    assert np.allclose(a.wrench[[0, 1, 3]], b.wrench[[0, 1, 3]])  # the rest is the same
    # a stored full reference reads as the live one
    again = StsProcessor()
    again.reset(stored)
    for _ in range(3):
        c = again.process(frame)
    assert c.wrench == pytest.approx(a.wrench)
