"""Drawing STS frames in NumPy/OpenCV: lit membrane, anti-aliased dots, noise, blur.

Images are (height, width, 3) RGB; float32 0-255 while composing, uint8 out.
Everything static (LED-lit background, solid dot colour, tint, noise tables) is
computed once in :class:`FrameDrawer`; per frame the dots are drawn as anti-aliased
discs at 1/16 px precision (``cv2.circle`` with ``shift=4``) into a coverage mask
that blends the dot colour over the background.
"""

from __future__ import annotations

import cv2
import numpy as np

from sim.sts.config import StsSimConfig

NOISE_TABLES = 8
SHIFT = 4  # cv2 fixed-point bits: 1/16 px


class FrameDrawer:
    """Composes tactile and visual frames for one image size and colour setting."""

    def __init__(self, config: StsSimConfig):
        c = self.config = config
        h, w = c.height, c.width
        ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
        cx, cy = (w - 1) / 2, (h - 1) / 2
        rn2 = ((xs - cx) / cx) ** 2 + ((ys - cy) / cy) ** 2
        vignette = 1.0 - c.vignette * rn2 / 2.0
        edge = np.minimum.reduce([xs, ys, w - 1 - xs, h - 1 - ys])
        ring = np.exp(-edge / c.ring_px) if c.ring_px > 0 else np.zeros_like(xs)
        bg = vignette[..., None] * np.asarray(c.background, np.float32)
        bg = bg * (1 - ring[..., None]) + ring[..., None] * np.asarray(c.ring_colour, np.float32)
        self.tactile_base = np.ascontiguousarray(bg, np.float32)
        self.dot_image = np.empty((h, w, 3), np.float32)
        self.dot_image[:] = np.asarray(c.dot_colour, np.float32)
        self.tint = np.empty((h, w, 3), np.float32)
        self.tint[:] = np.asarray(c.visual_tint, np.float32) * c.visual_tint_alpha
        self._mask = np.zeros((h, w), np.uint8)
        # the last coverage drawn, keyed by its discs in cv2's fixed point: dots that
        # have not moved (a still finger, a free membrane) draw the same mask again
        self._drawn: tuple[bytes, np.ndarray] | None = None
        self._weights: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        rng = np.random.default_rng(c.seed)
        self._noise = rng.normal(0.0, c.noise, (NOISE_TABLES, h, w, 3)).astype(np.float32)
        self._rng = rng

    def reseed(self, seed: int) -> None:
        """Restart the frame-to-frame noise from a state that depends only on ``seed``
        and the config's seed (the noise tables themselves stay)."""
        self._rng = np.random.default_rng([self.config.seed, int(seed)])

    def coverage(self, dots_px: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
        """(H, W) float32 anti-aliased coverage in [0, 1] of discs at (N, 2) px, radii (N,).

        The array is read-only: the same discs as last time (to cv2's 1/16 px) give the
        same array back without drawing them again."""
        mask = self._mask
        scale = float(1 << SHIFT)
        h, w = mask.shape
        xy = np.asarray(dots_px, float).reshape(-1, 2)
        r = np.asarray(radius_px, float).reshape(-1)
        # only finite discs of positive radius that reach the image: a dot pushed out of
        # view is not drawn, and no coordinate leaves cv2's integer range
        seen = np.isfinite(xy).all(1) & np.isfinite(r) & (r > 0)
        seen &= (xy[:, 0] > -r) & (xy[:, 0] < w - 1 + r) & (xy[:, 1] > -r) & (xy[:, 1] < h - 1 + r)
        xy, r = xy[seen], np.minimum(r[seen], float(max(h, w)))
        # cv2 puts integer coordinates at pixel centres, as our pixel convention does
        discs = np.empty((len(r), 3), np.int64)
        np.rint(xy * scale, out=discs[:, :2], casting="unsafe")
        np.rint(r * scale, out=discs[:, 2], casting="unsafe")
        key = discs.tobytes()
        if self._drawn is not None and self._drawn[0] == key:
            return self._drawn[1]
        mask[:] = 0
        for x, y, rr in discs.tolist():
            cv2.circle(mask, (x, y), rr, 255, -1, cv2.LINE_AA, SHIFT)
        cov = cv2.multiply(mask, 1.0 / 255.0, dtype=cv2.CV_32F)
        cov.setflags(write=False)
        self._drawn = (key, cov)
        self._weights.clear()
        return cov

    def _blend_weights(
        self, dots_px: np.ndarray, radius_px: np.ndarray, alpha: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The dot colour's weight (coverage times ``alpha``) and the background's, per
        pixel; kept with the coverage they come from."""
        cov = self.coverage(dots_px, radius_px)
        pair = self._weights.get(alpha)
        if pair is None:
            dot = cov if alpha == 1.0 else cov * np.float32(alpha)
            pair = self._weights[alpha] = (dot, 1.0 - dot)
        return pair

    def _finish(self, img: np.ndarray) -> np.ndarray:
        c = self.config
        if c.noise > 0:
            img = cv2.add(img, self._noise[self._rng.integers(NOISE_TABLES)])
        out = cv2.convertScaleAbs(img)  # saturates to 0..255
        if c.blur_sigma_px > 0:
            out = cv2.GaussianBlur(out, (3, 3), c.blur_sigma_px)
        return out

    def tactile(
        self,
        dots_px: np.ndarray,
        radius_px: np.ndarray,
        scene: np.ndarray | None = None,
        indentation: np.ndarray | None = None,
    ) -> np.ndarray:
        """LEDs on: lit membrane, bright dots; ``scene`` (H, W, 3) uint8 shows faintly;
        ``indentation`` (rows, cols) m on a grid spanning the image brightens the imprint."""
        c = self.config
        base: np.ndarray = self.tactile_base
        if indentation is not None and not np.isfinite(indentation).all():
            indentation = np.where(np.isfinite(indentation), indentation, 0.0)
        if indentation is not None and c.contact_shading > 0 and indentation.max() > 0:
            w = cv2.resize(indentation.astype(np.float32), (c.width, c.height))
            gain = 1.0 + c.contact_shading * np.tanh(w * (1.0 / c.shading_depth_m))
            base = cv2.multiply(base, cv2.merge((gain, gain, gain)))
        alpha = c.tactile_scene_alpha
        if scene is not None and alpha > 0:
            base = cv2.scaleAdd(scene.astype(np.float32), alpha, base)
        dot, back = self._blend_weights(dots_px, radius_px, 1.0)
        img = cv2.blendLinear(self.dot_image, base, dot, back)
        return self._finish(img)

    def visual(self, scene: np.ndarray, dots_px: np.ndarray, radius_px: np.ndarray) -> np.ndarray:
        """LEDs off: the scene through the clear membrane, its tint and faint dots."""
        c = self.config
        img = cv2.scaleAdd(scene.astype(np.float32), 1.0 - c.visual_tint_alpha, self.tint)
        if c.visual_dot_alpha > 0:
            dot, back = self._blend_weights(dots_px, radius_px, c.visual_dot_alpha)
            img = cv2.blendLinear(self.dot_image, img, dot, back)
        return self._finish(img)
