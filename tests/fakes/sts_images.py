"""A stand-in for the physical STS sensor: synthetic tactile (and visual) frames.

Tactile frames show a blue LED-lit membrane, a grid of bright cyan dots, an
LED ring bright at the border, vignetting and noise. Dots are displaced by
known fields (indentation seen by a pinhole camera, shear, twist) so tests can
check the pipeline's outputs against what was applied. Frames are RGB uint8,
(height, width, 3); positions are px, x to the right, y down.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.spatial import cKDTree


def _patch_weight(points: np.ndarray, centre, radius: float, falloff: float) -> np.ndarray:
    """1 inside ``radius`` of ``centre``, a Gaussian falloff of width ``falloff`` outside."""
    r = np.linalg.norm(points - np.asarray(centre, dtype=float), axis=1)
    return np.where(r <= radius, 1.0, np.exp(-(((r - radius) / falloff) ** 2)))


def indent(points, centre, radius: float, depth: float, principal) -> np.ndarray:
    """Dots of a membrane pushed toward a pinhole camera.

    The patch within ``radius`` px of ``centre`` moves toward the camera by
    ``dz / Z0 = depth * (1 - (r / radius)^2)^2``; a pinhole at ``principal``
    (px) sees each point at ``principal + (p - principal) / (1 - dz / Z0)``.
    """
    points = np.asarray(points, dtype=float)
    r = np.linalg.norm(points - np.asarray(centre, dtype=float), axis=1)
    dz = depth * np.clip(1.0 - (r / radius) ** 2, 0.0, None) ** 2
    o = np.asarray(principal, dtype=float)
    return o + (points - o) / (1.0 - dz)[:, None]


def shear(points, centre, radius: float, dx: float, dy: float, falloff: float = 8.0):
    """Dots inside the stuck patch move by (dx, dy) px; outside, a smooth falloff."""
    points = np.asarray(points, dtype=float)
    w = _patch_weight(points, centre, radius, falloff)
    return points + w[:, None] * np.array([dx, dy], dtype=float)


def twist(points, centre, radius: float, angle_rad: float, falloff: float = 8.0):
    """Dots rotate about ``centre`` by ``angle_rad`` (from +x toward +y) inside the patch."""
    points = np.asarray(points, dtype=float)
    c = np.asarray(centre, dtype=float)
    a = angle_rad * _patch_weight(points, c, radius, falloff)
    rel = points - c
    cos, sin = np.cos(a), np.sin(a)
    return c + np.column_stack(
        (cos * rel[:, 0] - sin * rel[:, 1], sin * rel[:, 0] + cos * rel[:, 1])
    )


@dataclass
class FakeSts:
    """The synthetic sensor. Defaults: the simulated 212 x 120 STS, 20 x 10 dots."""

    width: int = 212
    height: int = 120
    cols: int = 20
    rows: int = 10
    pitch: float = 9.9
    dot_radius: float = 3.0
    noise: float = 2.0
    background: tuple[float, float, float] = (30.0, 70.0, 180.0)
    dot_colour: tuple[float, float, float] = (60.0, 225.0, 235.0)
    ring_colour: tuple[float, float, float] = (140.0, 170.0, 255.0)
    ring_width: float = 3.0
    seed: int = 0
    rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        ys, xs = np.mgrid[0 : self.height, 0 : self.width]
        self._pix = np.column_stack((xs.ravel(), ys.ravel())).astype(float)
        edge = np.minimum.reduce([xs, ys, self.width - 1 - xs, self.height - 1 - ys])
        cx, cy = (self.width - 1) / 2, (self.height - 1) / 2
        rn2 = ((xs - cx) / cx) ** 2 + ((ys - cy) / cy) ** 2
        vignette = 1.0 - 0.2 * rn2
        ring = np.exp(-edge / self.ring_width)
        self._base = vignette[..., None] * np.array(self.background) + ring[..., None] * np.array(
            self.ring_colour
        )

    @property
    def principal(self) -> tuple[float, float]:
        return ((self.width - 1) / 2, (self.height - 1) / 2)

    @property
    def centre(self) -> tuple[float, float]:
        return self.principal

    def grid(self) -> np.ndarray:
        """(rows * cols, 2) px rest positions of the dots, centred in the image."""
        x0 = (self.width - 1 - (self.cols - 1) * self.pitch) / 2
        y0 = (self.height - 1 - (self.rows - 1) * self.pitch) / 2
        gx, gy = np.meshgrid(
            x0 + self.pitch * np.arange(self.cols), y0 + self.pitch * np.arange(self.rows)
        )
        return np.column_stack((gx.ravel(), gy.ravel()))

    def _finish(self, img: np.ndarray) -> np.ndarray:
        img = img + self.rng.normal(0.0, self.noise, img.shape)
        img = cv2.GaussianBlur(img, (3, 3), 0.7)
        return np.clip(img, 0, 255).astype(np.uint8)

    def coverage(self, dots: np.ndarray, radius: float | None = None) -> np.ndarray:
        """(H, W) anti-aliased dot coverage in [0, 1]."""
        radius = self.dot_radius if radius is None else radius
        dist, _ = cKDTree(dots).query(self._pix, k=1)
        return np.clip(radius + 0.5 - dist, 0.0, 1.0).reshape(self.height, self.width)

    def tactile(self, dots: np.ndarray | None = None) -> np.ndarray:
        """A tactile frame (LEDs on) with dots at ``dots`` (N, 2) px (default: at rest)."""
        dots = self.grid() if dots is None else dots
        cov = self.coverage(dots)[..., None]
        img = self._base * (1.0 - cov) + cov * np.array(self.dot_colour)
        return self._finish(img)

    def visual(self) -> np.ndarray:
        """A visual frame (LEDs off): a dim scene through the membrane, dots barely visible."""
        h, w = self.height, self.width
        ys, xs = np.mgrid[0:h, 0:w]
        img = np.zeros((h, w, 3))
        img[:] = (40 + 40 * xs / w)[..., None] * np.array([0.9, 0.8, 0.7])
        for _ in range(4):
            colour = self.rng.uniform(30, 200, 3)
            cx, cy = self.rng.uniform(0, w), self.rng.uniform(0, h)
            r = self.rng.uniform(10, 35)
            inside = (xs - cx) ** 2 + (ys - cy) ** 2 < r**2
            img[inside] = colour
        img = cv2.GaussianBlur(img, (0, 0), 2.0)
        cov = self.coverage(self.grid())[..., None]
        img = img * (1 - 0.05 * cov) + 0.05 * cov * np.array(self.dot_colour)
        return self._finish(img)


@dataclass
class RealLikeSts(FakeSts):
    """A 160 x 120 "real" recording: perspective-warped, dimmer dots, LED ring glare.

    ``raw_from_rectified`` (3x3) places rectified dot positions in the raw
    camera image; the processor's config gets its inverse as ``homography``.
    """

    width: int = 160
    height: int = 120
    cols: int = 15
    rows: int = 10
    pitch: float = 9.0
    dot_radius: float = 2.7
    noise: float = 2.5
    background: tuple[float, float, float] = (25.0, 55.0, 150.0)
    dot_colour: tuple[float, float, float] = (50.0, 120.0, 190.0)
    ring_colour: tuple[float, float, float] = (200.0, 230.0, 255.0)
    ring_width: float = 4.0

    def __post_init__(self) -> None:
        super().__post_init__()
        w, h = self.width - 1, self.height - 1
        rect = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
        raw = np.float32([[5, 3], [w - 2, 1], [w - 6, h - 1], [1, h - 5]])
        self.raw_from_rectified = cv2.getPerspectiveTransform(rect, raw).astype(np.float64)
        self.rectified_from_raw = np.linalg.inv(self.raw_from_rectified)
        ys, xs = np.mgrid[0 : h + 1, 0 : w + 1]
        glare = np.exp(-(((xs - w) / 14.0) ** 2 + ((ys - 2) / 9.0) ** 2))
        self._base = self._base + glare[..., None] * np.array([255.0, 255.0, 255.0])

    def to_raw(self, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 1, 2)
        return cv2.perspectiveTransform(pts, self.raw_from_rectified).reshape(-1, 2)

    def tactile(self, dots: np.ndarray | None = None) -> np.ndarray:
        """A raw frame; ``dots`` are rectified (N, 2) px positions (default: at rest)."""
        dots = self.grid() if dots is None else dots
        return super().tactile(self.to_raw(dots))
