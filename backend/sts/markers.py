"""Frame checks, perspective rectification and dot (marker) detection.

Coordinates are pixels of the rectified image: x to the right (column), y down
(row), origin at the centre of the top-left pixel.
"""

from __future__ import annotations

from typing import NamedTuple

import cv2
import numpy as np

from backend.sts.config import StsConfig
from backend.sts.errors import FrameFormatError

#: a blob whose principal variances differ by more than this is two dots run together
#: (two touching discs: about 5; a lone dot seen obliquely: under 1.5)
PAIR_ELONGATION = 2.5
#: ... provided it is also this much larger than the median blob
PAIR_AREA = 1.3


class _Blobs(NamedTuple):
    """A frame's thresholded blobs, as the centroid and split steps share them."""

    green: np.ndarray  # (H, W) uint8, the channel the dots are found in
    labels: np.ndarray  # (H, W) connected-component label of each pixel
    stats: np.ndarray  # OpenCV's per-label stats (bounding box, area)
    lab: np.ndarray  # label of each kept pixel
    pix: np.ndarray  # flat index of each kept pixel
    weight: np.ndarray  # green weight of each kept pixel (float64)


def _components(mask: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """8-connected components with stats and centroids. OpenCV's BBDT labelling gives
    the same labels as its default (Spaghetti) in half the time on the sensor's
    212 x 120 masks: 0.09 against 0.17 ms (measured on the calibration run's frames)."""
    return cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_BBDT)


class MarkerDetector:
    """Finds the bright dots of a tactile frame (DESIGN.md section 5, step 1).

    Steps: size check (or explicit resize), homography warp, adaptive Gaussian
    threshold of the green channel (a pixel is a dot pixel when it is brighter
    than its Gaussian-weighted local mean by more than ``threshold_c``),
    morphological opening, connected components kept inside the area window,
    green-weighted centroids (one per dot for a blob that is several touching dots),
    and markers within ``border_px`` of the edge dropped (the LED ring and warp edges
    live there).
    """

    def __init__(self, config: StsConfig):
        self.config = config
        w, h = config.size
        self._homography = (
            None if config.homography is None else np.asarray(config.homography, dtype=np.float64)
        )
        k = config.opening_px
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
        ys, xs = np.mgrid[0:h, 0:w]
        self._xs = xs.ravel().astype(np.float64)
        self._ys = ys.ravel().astype(np.float64)

    def prepare(self, image: np.ndarray) -> np.ndarray:
        """Check, optionally resize, and rectify a frame.

        image: (H, W, 3) or (H, W, 4) uint8 (RGB/BGR(A)). Returns the rectified
        (image_height, image_width, 3) uint8 frame. Raises FrameFormatError for
        another size (unless ``config.resize``), dtype or channel count.
        """
        cfg = self.config
        if not isinstance(image, np.ndarray):
            raise FrameFormatError(f"a frame must be a numpy array, got {type(image).__name__}")
        if image.ndim != 3 or image.shape[2] not in (3, 4):
            raise FrameFormatError(
                f"a frame must be (H, W, 3) RGB/BGR uint8, got shape {image.shape}"
            )
        if image.dtype != np.uint8:
            raise FrameFormatError(f"a frame must be uint8 (0-255), got dtype {image.dtype}")
        if image.shape[2] == 4:
            image = image[:, :, :3]
        h, w = image.shape[:2]
        if (w, h) != cfg.size:
            if not cfg.resize:
                raise FrameFormatError(
                    f"frame is {w}x{h} (width x height) but sensor config {cfg.name!r} expects "
                    f"{cfg.image_width}x{cfg.image_height}; use a config of image_width={w}, "
                    f"image_height={h} for this sensor, or set resize=True to resize explicitly"
                )
            image = cv2.resize(image, cfg.size, interpolation=cv2.INTER_AREA)
        if self._homography is not None:
            image = cv2.warpPerspective(
                image, self._homography, cfg.size, flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_REPLICATE,
            )  # fmt: skip
        return image

    def detect(self, image: np.ndarray) -> np.ndarray:
        """(K, 2) float64 marker centroids (x, y) in rectified px of a raw frame."""
        return self.detect_rectified(self.prepare(image))

    def detect_rectified(self, rectified: np.ndarray) -> np.ndarray:
        """(K, 2) float64 marker centroids of an already prepared frame."""
        cfg = self.config
        green = np.ascontiguousarray(rectified[:, :, 1])
        mask = cv2.adaptiveThreshold(
            green, 255, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY,
            cfg.threshold_block, -cfg.threshold_c,
        )  # fmt: skip
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._kernel)
        n, labels, stats, _ = _components(mask)
        if n <= 1:
            return np.zeros((0, 2))
        area = stats[:, cv2.CC_STAT_AREA]
        keep = (area >= cfg.min_area_px) & (area <= cfg.max_area_px)
        keep[0] = False  # background
        if not keep.any():
            return np.zeros((0, 2))
        # Green-weighted centroids over the kept components' pixels only.
        flat = labels.ravel()
        pix = np.flatnonzero(keep[flat])
        lab = flat[pix]
        weight = green.ravel()[pix].astype(np.float64)
        total = np.bincount(lab, weights=weight, minlength=n)
        cx = np.bincount(lab, weights=weight * self._xs[pix], minlength=n)
        cy = np.bincount(lab, weights=weight * self._ys[pix], minlength=n)
        idx = np.flatnonzero(keep & (total > 0))
        pts = np.column_stack((cx[idx] / total[idx], cy[idx] / total[idx]))
        pts = self._split_merged(_Blobs(green, labels, stats, lab, pix, weight), pts, idx)
        b = cfg.border_px
        inside = (
            (pts[:, 0] >= b)
            & (pts[:, 0] <= cfg.image_width - 1 - b)
            & (pts[:, 1] >= b)
            & (pts[:, 1] <= cfg.image_height - 1 - b)
        )
        return pts[inside]

    def _split_merged(self, blobs: _Blobs, pts: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """One centroid per dot for the blobs that are several dots run together (where
        the membrane is squeezed or magnified around a press, neighbouring dots touch and
        threshold as one; a dot lost that way reads, through its neighbours' spacing, as
        depth). A candidate is more than ``PAIR_AREA`` times the median blob's area.

        - One with two or more intensity peaks (local maxima of the green channel
          smoothed over half a typical dot's radius, at most one within a typical dot's
          radius) gives a green-weighted centroid per peak, from its pixels nearest that
          peak. Measured on the twin's real-matched optics, pressing the glass knob at
          the membrane's centre and 6 mm off it: every dot found, where the connected
          blobs alone lost 13-25 of 150 and made F~z per newton vary 0.5-1.55x with the
          press's position (0.96-1.15x with the split).
        - One with a single peak but elongated, its principal variances more than
          ``PAIR_ELONGATION`` apart (two discs merged so far that their tops join; a lone
          dot, even a magnified or slightly warped one, is near round), is cut across
          its major axis at its centroid, and each half gives one centroid.

        pts (K, 2) centroids of the kept components ``idx`` of ``blobs``."""
        a = blobs.stats[idx, cv2.CC_STAT_AREA].astype(np.float64)
        median = float(np.median(a))
        cand = np.flatnonzero(a > PAIR_AREA * median)
        if len(cand) == 0:
            return pts
        pts, idx, cand, peak_pts = self._split_by_peaks(blobs, pts, idx, cand, median)
        if len(cand):
            pts = self._split_pairs(blobs, pts, idx, cand)
        return np.concatenate((pts, peak_pts)) if len(peak_pts) else pts

    def _split_by_peaks(
        self, blobs: _Blobs, pts: np.ndarray, idx: np.ndarray, cand: np.ndarray, median_area: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Split the candidates ``cand`` (indices into ``idx``) that have two or more
        peaks (see :meth:`_split_merged`). Returns the centroids and labels of every
        other blob, the candidates left (their indices into those) and the split ones'
        centroids, (P, 2). Works on the candidates' bounding box only."""
        green, labels, stats, lab, pix, weight = blobs
        radius = max(1.0, float(np.sqrt(median_area / np.pi)))
        size = 2 * round(radius) + 1
        labs = idx[cand]
        left, top = stats[labs, cv2.CC_STAT_LEFT], stats[labs, cv2.CC_STAT_TOP]
        right = left + stats[labs, cv2.CC_STAT_WIDTH]
        bottom = top + stats[labs, cv2.CC_STAT_HEIGHT]
        h, w = green.shape
        # padded so that the smoothing and the peak window see what the whole image has
        pad = 2 * size
        x0, y0 = max(0, int(left.min()) - pad), max(0, int(top.min()) - pad)
        x1, y1 = min(w, int(right.max()) + pad), min(h, int(bottom.max()) + pad)
        smooth = cv2.GaussianBlur(green[y0:y1, x0:x1].astype(np.float32), (0, 0), 0.5 * radius)
        peak_top = cv2.dilate(smooth, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size)))
        is_cand = np.zeros(len(stats), dtype=bool)
        is_cand[labs] = True
        sub = labels[y0:y1, x0:x1]
        peak = (smooth >= peak_top) & is_cand[sub]
        # a flat top can tie over a few neighbouring pixels: one peak per tied patch
        n_p, _, _, found = _components(peak.astype(np.uint8))
        none = np.zeros((0, 2))
        if n_p <= 2:
            return pts, idx, cand, none
        peaks = found[1:]
        ij = np.rint(peaks).astype(np.intp)
        owner = sub[ij[:, 1], ij[:, 0]]
        peaks = peaks + (x0, y0)
        counts = np.bincount(owner, minlength=len(stats))
        split = is_cand & (counts >= 2)
        if not split.any():
            return pts, idx, cand, none
        use = split[owner]
        peaks, owner = peaks[use], owner[use]
        # each split blob's pixels go to the nearest of that blob's peaks
        order = np.argsort(owner, kind="stable")
        peaks, owner = peaks[order], owner[order]
        first = np.searchsorted(owner, owner)
        rank = np.arange(len(owner)) - first
        table = np.full((len(stats), int(rank.max()) + 1), -1, dtype=np.intp)
        table[owner, rank] = np.arange(len(owner))
        on = split[lab]
        w_on = weight[on]
        xs, ys = self._xs[pix[on]], self._ys[pix[on]]
        mine = table[lab[on]]
        px = np.where(mine >= 0, peaks[mine, 0], np.inf)
        py = np.where(mine >= 0, peaks[mine, 1], np.inf)
        nearest = np.argmin((px - xs[:, None]) ** 2 + (py - ys[:, None]) ** 2, axis=1)
        group = mine[np.arange(len(xs)), nearest]
        n = len(peaks)
        wt = np.bincount(group, weights=w_on, minlength=n)
        hx = np.bincount(group, weights=w_on * xs, minlength=n)
        hy = np.bincount(group, weights=w_on * ys, minlength=n)
        good = wt > 0
        peak_pts = np.column_stack((hx[good], hy[good])) / wt[good, None]
        keep = ~split[idx]
        # the candidates not split, renumbered into the kept centroids
        renumber = np.cumsum(keep) - 1
        return pts[keep], idx[keep], renumber[cand[keep[cand]]], peak_pts

    def _split_pairs(
        self, blobs: _Blobs, pts: np.ndarray, idx: np.ndarray, cand: np.ndarray
    ) -> np.ndarray:
        """Two centroids for each candidate blob ``cand`` (indices into ``pts`` and ``idx``) that is
        elongated (see :meth:`_split_merged`): each half of the blob, cut across its
        major axis at the centroid, gives one centroid."""
        lab, pix, weight = blobs.lab, blobs.pix, blobs.weight
        # per-label slot of the candidates; -1 for every other label
        slot = np.full(int(lab.max()) + 1 if len(lab) else 1, -1, dtype=np.intp)
        slot[idx[cand]] = np.arange(len(cand))
        s = slot[lab]
        on = s >= 0
        s, w = s[on], weight[on]
        dx = self._xs[pix[on]] - pts[cand[s], 0]
        dy = self._ys[pix[on]] - pts[cand[s], 1]
        c = len(cand)
        tot = np.bincount(s, weights=w, minlength=c)
        cxx = np.bincount(s, weights=w * dx * dx, minlength=c) / tot
        cyy = np.bincount(s, weights=w * dy * dy, minlength=c) / tot
        cxy = np.bincount(s, weights=w * dx * dy, minlength=c) / tot
        half_tr = 0.5 * (cxx + cyy)
        disc = np.sqrt(np.maximum(half_tr**2 - (cxx * cyy - cxy**2), 0.0))
        pair = half_tr + disc > PAIR_ELONGATION * np.maximum(half_tr - disc, 1e-9)
        if not pair.any():
            return pts
        ang = 0.5 * np.arctan2(2 * cxy, cxx - cyy)  # major axis of each candidate
        keep = pair[s]
        s, w, dx, dy = s[keep], w[keep], dx[keep], dy[keep]
        half = 2 * s + ((dx * np.cos(ang[s]) + dy * np.sin(ang[s])) > 0)
        wt = np.bincount(half, weights=w, minlength=2 * c)
        hx = np.bincount(half, weights=w * dx, minlength=2 * c)
        hy = np.bincount(half, weights=w * dy, minlength=2 * c)
        halves = np.flatnonzero(wt > 0)
        origin = pts[cand[halves // 2]]
        split = origin + np.column_stack((hx[halves], hy[halves])) / wt[halves, None]
        single = np.ones(len(pts), dtype=bool)
        single[cand[pair]] = False
        return np.concatenate((pts[single], split))


def dot_contrast(rectified: np.ndarray, markers: np.ndarray, block: int) -> float:
    """Median green-level contrast of the dots at ``markers`` against their surroundings.

    Contrast is the green value at each marker minus the Gaussian local mean of
    the same window the threshold uses. LED-lit tactile dots stand out by tens
    of levels; the faint dots of a visual (LEDs off) frame by a few.
    """
    if len(markers) == 0:
        return 0.0
    green = rectified[:, :, 1].astype(np.float32)
    sigma = 0.3 * ((block - 1) * 0.5 - 1) + 0.8  # OpenCV's sigma for a Gaussian window
    local = cv2.GaussianBlur(green, (block, block), sigma)
    ij = np.rint(markers).astype(np.intp)
    ys = np.clip(ij[:, 1], 0, green.shape[0] - 1)
    xs = np.clip(ij[:, 0], 0, green.shape[1] - 1)
    return float(np.median(green[ys, xs] - local[ys, xs]))


def grid_regularity(markers: np.ndarray) -> float:
    """Fraction of markers whose nearest-neighbour distance is within 25 % of the median.

    A lit dot grid scores near 1; blobs found in a visual (LEDs off) frame score low.
    """
    if len(markers) < 3:
        return 0.0

    from scipy.spatial import cKDTree

    dist, _ = cKDTree(markers).query(markers, k=2)
    nn = dist[:, 1]
    med = float(np.median(nn))
    if med <= 0:
        return 0.0
    return float(np.mean(np.abs(nn - med) <= 0.25 * med))
