"""Deterministic frames that look like what the rig records, for the store benchmark.

Encoding cost depends on content: all-zero arrays compress to nothing and
would flatter the store. These are rendered-looking scenes (shaded planes,
a textured floor, a cabinet door and handle, the finger in front) and
tactile frames (a lit membrane with a 20 x 10 grid of anti-aliased bright
dots, about 10 px pitch, displaced around a moving contact). Both are
(120, 212, 3) uint8 RGB.
"""

from __future__ import annotations

import cv2
import numpy as np

from sim.contract import IMAGE_HEIGHT as H
from sim.contract import IMAGE_WIDTH as W


def wrist_frame(i: int) -> np.ndarray:
    """A wrist-camera-like render at step ``i`` (the view drifts by a pixel a step)."""
    y, x = np.mgrid[0:H, 0:W].astype(np.float32)
    shift = float(i % 40)
    img = np.empty((H, W, 3), np.float32)
    wall = 150 + 40 * (y / H) - 15 * (x / W)
    img[...] = wall[..., None] * np.array([0.92, 0.95, 1.0], np.float32)
    floor = y > 78
    checker = ((((x + shift) // 14) + (y // 7)) % 2).astype(np.float32)
    shade = 95 + 50 * ((y - 78) / (H - 78)) + 20 * checker
    img[floor] = (shade[..., None] * np.array([0.85, 0.75, 0.6], np.float32))[floor]
    x0 = int(60 - shift)
    door = np.zeros((H, W), np.uint8)
    cv2.rectangle(door, (x0, 8), (x0 + 100, 76), 1, -1)
    grain = 8 * np.sin((x + shift) * 0.9) + 5 * np.sin(y * 0.31)
    door_col = (120 + 30 * (x - x0) / 100 + grain)[..., None] * np.array(
        [0.7, 0.5, 0.35], np.float32
    )
    img[door > 0] = door_col[door > 0]
    out = np.clip(img, 0, 255).astype(np.uint8)
    cv2.rectangle(out, (x0 + 70, 36), (x0 + 92, 42), (200, 200, 205), -1, cv2.LINE_AA)
    cv2.line(out, (x0 + 70, 39), (x0 + 92, 39), (240, 240, 245), 1, cv2.LINE_AA)
    finger = np.array([[96, H], [104, 88], [120, 86], [128, H]], np.int32)
    cv2.fillPoly(out, [finger], (40, 42, 48), cv2.LINE_AA)
    return out


def sts_frame(i: int, *, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    """A tactile-mode STS frame: lit membrane, LED vignette, dots pushed by a contact.

    noise: std of added Gaussian sensor noise in grey levels (0: noise-free; the
    twin's sensor adds 1.5 before its 0.6 px blur, which is what makes its frames
    compress so little).
    """
    y, x = np.mgrid[0:H, 0:W].astype(np.float32)
    r2 = ((x - W / 2) / (W / 2)) ** 2 + ((y - H / 2) / (H / 2)) ** 2
    base = (70 - 25 * r2)[..., None] * np.array([0.35, 0.8, 1.0], np.float32)
    img = np.clip(base, 0, 255).astype(np.uint8)
    cx, cy = 80 + 3 * (i % 20), 60.0
    depth = 4.0 * np.sin(np.pi * min(i, 60) / 60)
    shift_bits = 4
    scale = 1 << shift_bits
    for r in range(10):
        for c in range(20):
            px, py = 6 + 10.5 * c, 6 + 12 * r
            dx, dy = px - cx, py - cy
            falloff = np.exp(-(dx * dx + dy * dy) / (2 * 18.0**2))
            px += 0.08 * depth * dx * falloff
            py += 0.08 * depth * dy * falloff
            center = (int(px * scale), int(py * scale))
            cv2.circle(img, center, int(2.8 * scale), (170, 255, 235), -1, cv2.LINE_AA, shift_bits)
    if noise > 0:  # noise, then the lens blur, as the twin's sensor draws its frames
        rng = np.random.default_rng(seed + i)
        img = np.clip(img + rng.normal(0, noise, img.shape), 0, 255).astype(np.uint8)
    return cv2.GaussianBlur(img, (3, 3), 0.6)
