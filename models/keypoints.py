"""Spatial soft-argmax: feature maps -> expected keypoint coordinates.

For each channel, a softmax over all H x W cells gives a distribution; its expectation over a
grid of cell centres gives one (x, y) per channel. Coordinates are normalised image
coordinates in [-1, 1]: x along columns (left -1, right +1), y along rows (top -1, bottom +1),
with cell centres at ``(2 j + 1) / W - 1`` (the ``align_corners=False`` convention), so a
feature cell maps to the image region it covers whatever the stride.
"""

from __future__ import annotations

import torch
from torch import nn


def cell_centres(n: int, device: torch.device | None = None) -> torch.Tensor:
    """(n,) normalised coordinates of the centres of n equal cells spanning [-1, 1]."""
    return (2.0 * torch.arange(n, device=device, dtype=torch.float32) + 1.0) / n - 1.0


class SpatialSoftArgmax(nn.Module):
    """(B, C, H, W) -> (B, 2 C) as [x_0, y_0, x_1, y_1, ...] in normalised coordinates.

    ``learn_temperature``: a learned scalar divides the logits before the softmax (starts at
    ``temperature``), as in deep spatial autoencoders.
    """

    def __init__(self, temperature: float = 1.0, learn_temperature: bool = True) -> None:
        super().__init__()
        t = torch.tensor(float(temperature))
        if learn_temperature:
            self.temperature = nn.Parameter(t)
        else:
            self.register_buffer("temperature", t)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        b, c, h, w = features.shape
        logits = features.reshape(b, c, h * w) / self.temperature
        weights = torch.softmax(logits, dim=-1).reshape(b, c, h, w)
        xs = cell_centres(w, features.device).to(features.dtype)
        ys = cell_centres(h, features.device).to(features.dtype)
        x = (weights.sum(dim=2) * xs).sum(dim=-1)  # marginal over rows, then columns
        y = (weights.sum(dim=3) * ys).sum(dim=-1)
        return torch.stack((x, y), dim=-1).reshape(b, 2 * c)
