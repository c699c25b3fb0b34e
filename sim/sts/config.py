"""Settings of the simulated STS sensor (DESIGN.md section 4).

One frozen dataclass, validated on construction. Pixel quantities refer to the
212 x 120 sensor image (x to the right = tool +x, y down = tool +y); lengths in
m, stiffnesses in SI units. Colours are RGB 0-255.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

from studio.configs import ConfigError

Mode = Literal["visual", "tactile"]
MODES: tuple[str, ...] = ("visual", "tactile")
ForceSource = Literal["contact", "pad"]


@dataclass(frozen=True)
class StsSimConfig:
    """How the simulated STS turns a MuJoCo state into a (height, width, 3) RGB frame.

    Geometry: ``dot_cols`` x ``dot_rows`` dots at ``dot_pitch_px`` (at rest, seen by
    the camera), ``dot_radius_px`` across-radius at rest, centred in the image.
    Ray grid: ``ray_cols`` x ``ray_rows`` rays from the sensor camera through the
    membrane; objects up to ``ray_range_m`` beyond the membrane are seen.
    Gel: ``foundation_modulus`` (N/m^3) of the Winkler layer; ``shear_stiffness``
    (N/m) and ``twist_stiffness`` (Nm/rad) of the stuck patch, None = the pad
    joints' spring stiffness in the model; ``falloff_m`` width of the smooth decay
    of shear and twist outside the contact patch; ``dilation`` radial in-plane
    displacement per m of indentation; ``smoothing_m`` membrane smoothing of the
    indentation field (Gaussian sigma).
    Forces: ``force_source`` "contact" (``mj_contactForce`` on contacts of the
    membrane geom) or "pad" (the pad joints' spring forces).
    Image: LED-lit ``background`` with ``vignette`` (0-1 darkening at the corners),
    LED ring ``ring_colour`` of width ``ring_px``, ``dot_colour``; in tactile mode
    the scene shows with weight ``tactile_scene_alpha`` (0 skips the GL render) and the
    imprint brightens the lit gel by up to ``contact_shading`` (a fraction, reached
    smoothly over ``shading_depth_m`` of indentation); in
    visual mode the membrane adds ``visual_tint`` with weight ``visual_tint_alpha``
    and the dots show with weight ``visual_dot_alpha``; Gaussian ``noise`` (grey
    levels, std) and ``blur_sigma_px`` (0 = none).
    ``mode_latency_frames``: 0 shows a mode change at the next frame, 1 one frame
    later (like the real LED link). ``seed`` seeds the image noise.
    """

    width: int = 212
    height: int = 120
    camera: str = "sts_camera"
    membrane_geom: str = "sts_membrane"
    tool_site: str = "tool"
    dot_cols: int = 20
    dot_rows: int = 10
    dot_pitch_px: float = 9.8
    dot_radius_px: float = 3.0
    ray_cols: int = 36
    ray_rows: int = 20
    ray_range_m: float = 0.01
    foundation_modulus: float = 1.2e7
    shear_stiffness: float | None = None
    twist_stiffness: float | None = None
    falloff_m: float = 0.004
    dilation: float = 0.15
    smoothing_m: float = 0.0008
    default_radius_m: float = 0.02
    force_source: ForceSource = "contact"
    background: tuple[float, float, float] = (28.0, 62.0, 175.0)
    vignette: float = 0.3
    ring_colour: tuple[float, float, float] = (150.0, 190.0, 255.0)
    ring_px: float = 3.0
    dot_colour: tuple[float, float, float] = (150.0, 235.0, 240.0)
    tactile_scene_alpha: float = 0.06
    contact_shading: float = 0.25
    shading_depth_m: float = 0.001
    visual_tint: tuple[float, float, float] = (200.0, 215.0, 235.0)
    visual_tint_alpha: float = 0.08
    visual_dot_alpha: float = 0.02
    noise: float = 1.5
    blur_sigma_px: float = 0.6
    mode_latency_frames: int = 0
    seed: int = 0
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.width < 32 or self.height < 32:
            raise ConfigError(f"image {self.width}x{self.height} too small; need >= 32 x 32 px")
        if self.dot_cols < 2 or self.dot_rows < 2:
            raise ConfigError(f"need >= 2 x 2 dots, got {self.dot_cols} x {self.dot_rows}")
        span_x = (self.dot_cols - 1) * self.dot_pitch_px + 2 * self.dot_radius_px
        span_y = (self.dot_rows - 1) * self.dot_pitch_px + 2 * self.dot_radius_px
        if span_x >= self.width or span_y >= self.height:
            raise ConfigError(
                f"dot grid {self.dot_cols} x {self.dot_rows} at {self.dot_pitch_px} px pitch "
                f"({span_x:.0f} x {span_y:.0f} px) does not fit the {self.width} x "
                f"{self.height} image; use fewer dots or a smaller pitch"
            )
        if not 0.5 <= self.dot_radius_px < self.dot_pitch_px / 2:
            raise ConfigError(
                f"dot_radius_px must be in [0.5, pitch/2 = {self.dot_pitch_px / 2}), "
                f"got {self.dot_radius_px}"
            )
        if self.ray_cols < 2 or self.ray_rows < 2:
            raise ConfigError(f"need >= 2 x 2 rays, got {self.ray_cols} x {self.ray_rows}")
        for name in (
            "ray_range_m",
            "foundation_modulus",
            "falloff_m",
            "default_radius_m",
            "shading_depth_m",
        ):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("shear_stiffness", "twist_stiffness"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ConfigError(f"{name} must be > 0 or None (model's pad spring), got {v}")
        for name in ("dilation", "smoothing_m", "noise", "blur_sigma_px", "ring_px"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in (
            "vignette",
            "tactile_scene_alpha",
            "visual_tint_alpha",
            "visual_dot_alpha",
            "contact_shading",
        ):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.force_source not in ("contact", "pad"):
            raise ConfigError(f"force_source must be 'contact' or 'pad', got {self.force_source!r}")
        if self.mode_latency_frames not in (0, 1, 2, 3):
            raise ConfigError(
                f"mode_latency_frames must be 0 (next frame) .. 3, got {self.mode_latency_frames}"
            )

    def replace(self, **changes: object) -> StsSimConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


def check_mode(mode: str) -> str:
    """Return ``mode`` if it is a valid STS mode, else raise ConfigError naming the valid ones."""
    if mode not in MODES:
        raise ConfigError(f"unknown STS mode {mode!r}; valid modes: {', '.join(MODES)}")
    return mode
