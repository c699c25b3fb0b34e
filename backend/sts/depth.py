"""Per-marker depth from marker spacing (DESIGN.md section 5, step 7).

The medial axis between dots is the set of their Voronoi edges. A dot's distance to
the medial axis, ``d``, is half the distance to its nearest neighbour; we take the
mean over its ``neighbours`` (default 2) nearest neighbours, so that one undetected
neighbour does not read as depth.

A pinhole camera sees a membrane patch pushed toward it by ``dz`` magnified by
``Z0 / (Z0 - dz)``, so ``d / d0 = Z0 / (Z0 - dz)`` and ``dz / Z0 = 1 - d0 / d``.
Depth is therefore dimensionless (a fraction of the camera-to-membrane distance),
positive when the membrane is pressed in toward the camera, and clipped below
``depth_min`` (pulling away or noise reads as ``depth_min``).

Why the nearest neighbours of the *current* detections, and not the mean spacing of
the tracked markers' fixed reference neighbours:

- pressing magnifies the patch in every direction, so even the nearest neighbours
  move apart; shear does not: a patch that slides along x stretches its trailing
  side only along x and a sheared grid (rows sliding past each other) lengthens only
  its diagonal and vertical links, while each dot keeps two neighbours at the rest
  pitch. A mean over all Voronoi neighbours reads these as depth (measured on the
  twin: F~z per newton 1.5-5x higher when the shear exceeds half the normal force);
  the nearest neighbours do not.
- it needs no marker identities: a fast shear that moves dots further between frames
  than the tracking window (the tracker then mislabels whole rows) leaves the depth
  untouched. Depth is sampled on the reference grid (each reference marker takes the
  median depth of the detections near its rest position), so the field keeps one
  value per reference marker, whatever the tracker did.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def medial_distance(
    points: np.ndarray, neighbours: int = 2, tree: cKDTree | None = None
) -> np.ndarray:
    """(N,) px distance from each point to the medial axis of ``points`` (N, 2):
    half the mean distance to its ``neighbours`` nearest other points (0 for a lone
    point). ``tree``: a cKDTree of ``points`` if one is at hand."""
    n = len(points)
    k = min(neighbours, n - 1)
    if k < 1:
        return np.zeros(n)
    dist, _ = (tree or cKDTree(points)).query(points, k=k + 1)
    return 0.5 * np.asarray(dist, dtype=np.float64).reshape(n, k + 1)[:, 1:].mean(axis=1)


class SpacingDepth:
    """Depth at each reference marker from the spacing of the detected dots.

    reference: (M, 2) px marker positions of the no-contact frame.
    depth_min: the clip below (pulled away / noise).
    neighbours: nearest neighbours a dot's spacing is averaged over.
    """

    def __init__(self, reference: np.ndarray, depth_min: float = 0.0, neighbours: int = 2):
        self.reference = np.array(reference, dtype=np.float64).reshape(-1, 2)
        self.depth_min = float(depth_min)
        self.neighbours = int(neighbours)
        self.m = len(self.reference)
        self.d0 = medial_distance(self.reference, self.neighbours)
        self._tree = cKDTree(self.reference) if self.m else None
        d0 = self.d0[self.d0 > 0]
        #: px; a reference marker takes the median depth of the detections this close
        #: to its rest position: 0.8 of the pitch, so that under a magnification of up
        #: to ~10 % (the dots moving apart) every rest position has one or more
        self.sample_radius = float(1.6 * np.median(d0)) if len(d0) else 0.0

    def depth(self, detections: np.ndarray, tree: cKDTree | None = None) -> np.ndarray:
        """(M,) dimensionless depth ``max(1 - d0 / d, depth_min)`` at each reference
        marker from this frame's (K, 2) px detections: the median over the detections
        within ``sample_radius`` of its rest position (a median so that a lone dot
        whose neighbours merged or left the image, and so seem far, does not read as a
        press); ``depth_min`` where there are none. ``tree``: a cKDTree of the
        detections, if the caller has one."""
        out = np.full(self.m, self.depth_min)
        pts = np.asarray(detections, dtype=np.float64).reshape(-1, 2)
        if len(pts) < 2 or self._tree is None:
            return out
        tree = tree if tree is not None else cKDTree(pts)
        d = medial_distance(pts, self.neighbours, tree)
        # d0 of the reference marker nearest each detection: the pitch varies over the
        # image (perspective), so compare like with like
        _, near_ref = self._tree.query(pts)
        d0 = self.d0[near_ref]
        per_det = np.full(len(pts), self.depth_min)
        ok = (d > 0) & (d0 > 0)
        per_det[ok] = np.maximum(1.0 - d0[ok] / d[ok], self.depth_min)
        k = min(4, len(pts))  # 0.8 pitch around a point holds at most 4 dots of a grid
        dist, idx = tree.query(self.reference, k=k, distance_upper_bound=self.sample_radius)
        dist, idx = dist.reshape(self.m, k), idx.reshape(self.m, k)
        near = np.sort(np.where(np.isfinite(dist), np.append(per_det, 0.0)[idx], np.inf), axis=1)
        count = np.isfinite(dist).sum(axis=1)
        seen = np.flatnonzero(count)
        lo = near[seen, (count[seen] - 1) // 2]
        hi = near[seen, count[seen] // 2]
        out[seen] = 0.5 * (lo + hi)  # the median of the finite entries (inf sorts last)
        return out
