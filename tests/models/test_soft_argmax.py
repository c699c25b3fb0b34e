"""Spatial soft-argmax finds a bright spot at its image coordinates."""

from __future__ import annotations

import pytest
import torch

from models.keypoints import SpatialSoftArgmax, cell_centres


@pytest.mark.parametrize("h, w", [(4, 7), (9, 5), (6, 6)])
def test_single_bright_spot_is_located_at_its_cell_centre(h, w):
    sa = SpatialSoftArgmax(learn_temperature=False)
    positions = [(0, 0), (h - 1, w - 1), (h // 2, w // 3), (0, w - 1), (h - 1, 1)]
    maps = torch.zeros(1, len(positions), h, w)
    for c, (r, col) in enumerate(positions):
        maps[0, c, r, col] = 50.0
    out = sa(maps).reshape(len(positions), 2)
    for c, (r, col) in enumerate(positions):
        want_x = (2 * col + 1) / w - 1
        want_y = (2 * r + 1) / h - 1
        assert out[c, 0].item() == pytest.approx(want_x, abs=1e-4)
        assert out[c, 1].item() == pytest.approx(want_y, abs=1e-4)


def test_uniform_map_gives_the_image_centre_and_grid_spans_pixel_centres():
    out = SpatialSoftArgmax()(torch.zeros(2, 3, 5, 8))
    assert out.shape == (2, 6)
    assert torch.allclose(out, torch.zeros_like(out), atol=1e-6)
    assert torch.allclose(cell_centres(4), torch.tensor([-0.75, -0.25, 0.25, 0.75]))


def test_spot_between_two_cells_lands_between_their_centres():
    maps = torch.full((1, 1, 3, 4), -50.0)
    maps[0, 0, 1, 1] = maps[0, 0, 1, 2] = 50.0
    x, y = SpatialSoftArgmax(learn_temperature=False)(maps)[0]
    assert x.item() == pytest.approx(0.0, abs=1e-4)
    assert y.item() == pytest.approx(0.0, abs=1e-4)
