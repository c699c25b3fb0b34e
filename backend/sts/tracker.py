"""Marker tracking against a no-contact reference (DESIGN.md section 5, steps 2-6).

All positions and displacements are (N, 2) float64 px in the rectified image,
x to the right, y down. A displacement is ``tracked position - reference``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from backend.sts.config import StsConfig


@dataclass(frozen=True)
class TrackStep:
    """What one frame did to the tracker.

    displacement: (M, 2) px, low-passed, after outlier rejection.
    matched: (M,) bool, reference markers matched to a detection this frame.
    deadband_reset: True when the frame was within the dead-band and the
        tracker snapped back to the reference (displacement exactly zero).
    outliers: number of markers replaced by their neighbours' mean.
    patch_px: the largest displacement of a patch of markers this frame (px; see
        :func:`patch_displacement`), raw: before the dead-band, the tracking window
        and the low-pass. The contact flag's fast signal.
    """

    displacement: np.ndarray
    matched: np.ndarray
    deadband_reset: bool
    outliers: int
    patch_px: float = 0.0


def patch_displacement(raw: np.ndarray, hit: np.ndarray, patches: np.ndarray) -> float:
    """The largest coherent displacement of a patch of markers (px).

    raw: (M, 2) px displacement of each reference marker's detection (rows where
    ``hit`` is False are ignored); patches: (M, P) indices, each marker and its
    reference neighbours. Per patch, the component-wise median of its matched
    members' displacements (a patch needs at least half its members matched); the
    result is the largest median's length. A press moves a patch of dots together,
    while a dot's own detection noise or a lone misdetection does not survive the
    median: at the first touch a single frame shows it, where the mean over the whole
    membrane (which the press barely moves) takes several.
    """
    if not hit.any():
        return 0.0
    member = hit[patches]
    vals = raw[patches]  # (M, P, 2)
    vals[~member] = np.inf  # unmatched members sort last
    n = member.sum(axis=1)
    vals.sort(axis=1)
    ok = n * 2 >= patches.shape[1]
    if not ok.any():
        return 0.0
    vals, k = vals[ok], n[ok]
    rows = np.arange(len(vals))
    med = 0.5 * (vals[rows, (k - 1) // 2] + vals[rows, k // 2])
    return float(np.hypot(med[:, 0], med[:, 1]).max())


def _nearest_unique(tree: cKDTree, query: np.ndarray, radius: float) -> np.ndarray:
    """Index into the tree's points for each query row, -1 where none within ``radius``.

    Each tree point is given to at most one query row (the closest).
    """
    dist, idx = tree.query(query, k=1, distance_upper_bound=radius)
    out = np.full(len(query), -1, dtype=np.intp)
    ok = np.flatnonzero(np.isfinite(dist))
    if len(ok) == 0:
        return out
    order = ok[np.argsort(dist[ok], kind="stable")]
    _, first = np.unique(idx[order], return_index=True)
    winners = order[first]
    out[winners] = idx[winners]
    return out


class MarkerTracker:
    """Tracks the reference markers through frames of detections.

    reference: (M, 2) px marker positions of a no-contact frame (M > neighbours).

    Per frame (:meth:`step`): dead-band reset when the detections matched to the
    reference within ``reference_match_px`` have a total (Frobenius) displacement
    under ``deadband_px`` and at least half the reference is matched; otherwise
    each tracked marker takes the nearest detection within ``track_radius_px``
    (unmatched markers hold), cumulative displacements are formed, a marker
    deviating from its ``neighbours`` nearest reference neighbours' mean (over
    the neighbours matched this frame) by more
    than ``mean + outlier_std * std`` of all deviations (and by at least
    ``outlier_min_px``) is replaced by that mean, and the result is low-passed
    with weight ``lowpass_new`` on the new value.
    """

    def __init__(self, reference: np.ndarray, config: StsConfig):
        self.config = config
        self.reference = np.array(reference, dtype=np.float64).reshape(-1, 2)
        m = len(self.reference)
        k = min(config.neighbours, m - 1)
        _, idx = cKDTree(self.reference).query(self.reference, k=k + 1)
        self.neighbours = np.asarray(idx, dtype=np.intp).reshape(m, k + 1)[:, 1:]
        self.patches = np.concatenate([np.arange(m)[:, None], self.neighbours], axis=1)
        self.tracked = self.reference.copy()
        self.filtered = np.zeros_like(self.reference)

    def _neighbour_mean(self, disp: np.ndarray, matched: np.ndarray) -> np.ndarray:
        """(M, 2) mean displacement of each marker's neighbours, over those seen this frame.

        Held (unmatched) neighbours are left out so a dot that vanished does not
        drag its neighbours back; where no neighbour was seen, all are used.
        """
        w = matched[self.neighbours].astype(np.float64)
        seen = w.sum(axis=1)
        w[seen == 0] = 1.0
        w /= w.sum(axis=1, keepdims=True)
        return np.einsum("mk,mkd->md", w, disp[self.neighbours])

    def step(self, detections: np.ndarray, tree: cKDTree | None = None) -> TrackStep:
        """Advance by one frame of (K, 2) px detections (``tree``: their cKDTree, if
        the caller has one)."""
        cfg = self.config
        ref = self.reference
        m = len(ref)
        if len(detections) == 0:
            return TrackStep(self.filtered.copy(), np.zeros(m, dtype=bool), False, 0)
        tree = tree if tree is not None else cKDTree(detections)
        to_ref = _nearest_unique(tree, ref, cfg.reference_match_px)
        hit = to_ref >= 0
        raw = np.zeros_like(ref)
        raw[hit] = detections[to_ref[hit]] - ref[hit]
        patch = patch_displacement(raw, hit, self.patches)
        if hit.sum() * 2 >= m:
            delta = raw[hit]
            if float(np.sqrt(np.einsum("ij,ij->", delta, delta))) < cfg.deadband_px:
                self.tracked = ref.copy()
                self.filtered = np.zeros_like(ref)
                return TrackStep(self.filtered.copy(), hit, True, 0, patch)

        to_det = _nearest_unique(tree, self.tracked, cfg.track_radius_px)
        matched = to_det >= 0
        self.tracked[matched] = detections[to_det[matched]]
        disp = self.tracked - ref

        nb_mean = self._neighbour_mean(disp, matched)
        dev = np.linalg.norm(disp - nb_mean, axis=1)
        limit = max(float(dev.mean() + cfg.outlier_std * dev.std()), cfg.outlier_min_px)
        outlier = dev > limit
        n_out = int(outlier.sum())
        if n_out:
            disp[outlier] = nb_mean[outlier]
            self.tracked[outlier] = ref[outlier] + disp[outlier]

        a = cfg.lowpass_new
        self.filtered = a * disp + (1.0 - a) * self.filtered
        return TrackStep(self.filtered.copy(), matched, False, n_out, patch)
