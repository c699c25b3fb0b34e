"""Marker detection on synthetic frames: dots run together are still two markers."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from backend.sts.config import StsConfig
from backend.sts.markers import MarkerDetector


def test_two_touching_dots_are_two_markers_and_a_big_round_dot_is_one(sensor):
    det = MarkerDetector(StsConfig())
    dots = sensor.grid().copy()
    a, b = 45, 46  # neighbours in one row, squeezed until they touch (as around a press)
    mid = 0.5 * (dots[a] + dots[b])
    dots[a], dots[b] = mid - [3.0, 0.0], mid + [3.0, 0.0]
    found = det.detect(sensor.tactile(dots))
    dist, _ = cKDTree(found).query(dots[[a, b]])
    assert np.all(dist < 1.0), dist  # each of the two is found where it is
    assert abs(len(found) - len(det.detect(sensor.tactile()))) <= 1

    one = sensor.grid()[[55]]  # one dot, drawn magnified: still one marker
    img = sensor.tactile(np.zeros((0, 2)))
    cov = sensor.coverage(one, radius=4.5)[..., None]
    big = (img * (1 - cov) + np.array([150, 235, 240]) * cov).astype(np.uint8)
    found = det.detect(big)
    assert len(found) == 1 and np.linalg.norm(found[0] - one[0]) < 1.0


def test_dots_run_together_in_a_square_and_a_row_of_three_are_each_found(sensor):
    # around a press neighbouring dots touch and threshold as one blob of several dots;
    # a dot lost that way reads, through its neighbours' spacing, as depth
    det = MarkerDetector(StsConfig())
    dots = sensor.grid().copy()
    square, row = [64, 65, 84, 85], [47, 48, 49]
    h = 3.3  # the dots' gap closes: 6.6 px apart, radius 3
    dots[square] = dots[square].mean(axis=0) + np.array([[-h, -h], [h, -h], [-h, h], [h, h]])
    dots[row] = dots[row].mean(axis=0) + np.array([[-2 * h, 0], [0, 0], [2 * h, 0]])
    found = det.detect(sensor.tactile(dots))
    dist, _ = cKDTree(found).query(dots[square + row])
    assert np.all(dist < 0.4), dist
    assert len(found) == len(dots)  # one marker per dot, none extra
