"""Frame checks, perspective rectification and dot (marker) detection.

Coordinates are pixels of the rectified image: x to the right (column), y down
(row), origin at the centre of the top-left pixel.
"""

from __future__ import annotations

import cv2
import numpy as np

from backend.sts.config import StsConfig
from backend.sts.errors import FrameFormatError

#: a blob whose principal variances differ by more than this is two dots run together
#: (two touching discs: about 5; a lone dot seen obliquely: under 1.5)
PAIR_ELONGATION = 2.5
#: ... provided it is also this much larger than the median blob
PAIR_AREA = 1.3


class MarkerDetector:
    """Finds the bright dots of a tactile frame (DESIGN.md section 5, step 1).

    Steps: size check (or explicit resize), homography warp, adaptive Gaussian
    threshold of the green channel (a pixel is a dot pixel when it is brighter
    than its Gaussian-weighted local mean by more than ``threshold_c``),
    morphological opening, connected components kept inside the area window,
    green-weighted centroids (two for a blob that is two touching dots), and
    markers within ``border_px`` of the edge dropped (the LED ring and warp edges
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
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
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
        pts = self._split_pairs(pts, idx, area, lab, pix, weight)
        b = cfg.border_px
        inside = (
            (pts[:, 0] >= b)
            & (pts[:, 0] <= cfg.image_width - 1 - b)
            & (pts[:, 1] >= b)
            & (pts[:, 1] <= cfg.image_height - 1 - b)
        )
        return pts[inside]

    def _split_pairs(
        self,
        pts: np.ndarray,
        idx: np.ndarray,
        area: np.ndarray,
        lab: np.ndarray,
        pix: np.ndarray,
        weight: np.ndarray,
    ) -> np.ndarray:
        """Two centroids for each blob that is two dots run together (where the
        membrane is squeezed around a press, neighbouring dots touch and threshold
        as one): more than ``PAIR_AREA`` times the median blob's area and elongated,
        its principal variances more than ``PAIR_ELONGATION`` apart (a lone dot, even a
        magnified or slightly warped one, is near round). Each half of the blob, cut
        across its major axis at the centroid, gives one centroid.

        pts (K, 2) centroids of the kept components ``idx``; ``area`` per label;
        ``lab``, ``pix``, ``weight``: label, flat index and green weight of each kept
        pixel."""
        a = area[idx].astype(np.float64)
        cand = np.flatnonzero(a > PAIR_AREA * np.median(a))
        if len(cand) == 0:
            return pts
        # per-label slot of the candidates; -1 for every other label
        slot = np.full(int(area.shape[0]), -1, dtype=np.intp)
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
