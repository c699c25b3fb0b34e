"""Per-marker depth from marker spacing (DESIGN.md section 5, step 7).

The medial axis between dots is the set of Voronoi edges of the reference
markers. The edge a marker shares with a Voronoi neighbour lies on their
perpendicular bisector, at half their separation from each. A marker's
distance to the medial axis, ``d``, is the mean of these half separations over
its Voronoi neighbours (the neighbour set is fixed at the reference, so ``d0``
and ``d`` use the same edges).

A pinhole camera sees a membrane patch pushed toward it by ``dz`` magnified by
``Z0 / (Z0 - dz)``, so ``d / d0 = Z0 / (Z0 - dz)`` and ``dz / Z0 = 1 - d0 / d``.
Depth is therefore dimensionless (a fraction of the camera-to-membrane
distance), positive when the membrane is pressed in toward the camera, and
clipped below ``depth_min`` (pulling away or noise reads as ``depth_min``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import QhullError, Voronoi, cKDTree


def voronoi_edges(reference: np.ndarray, max_ratio: float = 2.0) -> np.ndarray:
    """(P, 2) int index pairs of Voronoi neighbours among ``reference`` (M, 2) px.

    Pairs further apart than ``max_ratio`` times the median nearest-neighbour
    distance are dropped: across the hull or a gap they are not neighbours on
    the membrane.
    """
    m = len(reference)
    if m < 4:
        return np.zeros((0, 2), dtype=np.intp)
    try:
        pairs = Voronoi(reference).ridge_points.astype(np.intp)
    except QhullError:  # degenerate (e.g. collinear) marker sets
        _, idx = cKDTree(reference).query(reference, k=min(3, m))
        pairs = np.array([(i, j) for i, row in enumerate(idx) for j in row[1:]], dtype=np.intp)
    lengths = np.linalg.norm(reference[pairs[:, 0]] - reference[pairs[:, 1]], axis=1)
    nn, _ = cKDTree(reference).query(reference, k=2)
    limit = max_ratio * float(np.median(nn[:, 1]))
    return pairs[lengths <= limit]


class SpacingDepth:
    """Depth of each reference marker from the spacing of its tracked positions.

    reference: (M, 2) px marker positions of the no-contact frame.
    """

    def __init__(self, reference: np.ndarray, depth_min: float = 0.0):
        self.depth_min = float(depth_min)
        self.m = len(reference)
        self.edges = voronoi_edges(reference)
        self._ends = np.concatenate((self.edges[:, 0], self.edges[:, 1]))
        self._count = np.bincount(self._ends, minlength=self.m).astype(np.float64)
        self._has = self._count > 0
        self.d0 = self.medial_distance(reference)

    def medial_distance(self, positions: np.ndarray) -> np.ndarray:
        """(M,) mean distance (px) from each marker to its Voronoi edges; 0 where it has none."""
        seg = positions[self.edges[:, 0]] - positions[self.edges[:, 1]]
        half = 0.5 * np.sqrt(np.einsum("ij,ij->i", seg, seg))
        total = np.bincount(self._ends, weights=np.concatenate((half, half)), minlength=self.m)
        out = np.zeros(self.m)
        np.divide(total, self._count, out=out, where=self._has)
        return out

    def depth(self, positions: np.ndarray) -> np.ndarray:
        """(M,) dimensionless depth ``max(1 - d0 / d, depth_min)``; ``depth_min`` where undefined."""
        d = self.medial_distance(positions)
        out = np.full(self.m, self.depth_min)
        ok = self._has & (d > 0)
        out[ok] = np.maximum(1.0 - self.d0[ok] / d[ok], self.depth_min)
        return out
