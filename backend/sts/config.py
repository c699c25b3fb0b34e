"""Per-sensor settings of the STS processing pipeline (DESIGN.md section 5).

One :class:`StsConfig` describes one physical sensor (or the twin's simulated
one). It is a typed, frozen dataclass that round-trips through JSON so it can
be stored beside the data it processed. Defaults are the DESIGN.md numbers and
run as they are on the simulated 212 x 120 sensor; :data:`PRESETS` holds named
starting points (``sim``, ``real``) keyed by name.

Pixel units throughout; image x to the right, y down.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backend.sts.errors import FrameFormatError
from sim.configs import ConfigError
from sim.contract import IMAGE_HEIGHT, IMAGE_WIDTH

Homography = tuple[
    tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
]


def _as_homography(value: Any) -> Homography | None:
    """Coerce a nested 3x3 sequence (lists from JSON, a numpy array) to tuples."""
    if value is None:
        return None
    try:
        rows = [tuple(float(v) for v in row) for row in value]
    except TypeError as exc:
        raise ConfigError(f"homography must be a 3x3 list of numbers, got {value!r}") from exc
    if len(rows) != 3 or any(len(r) != 3 for r in rows):
        raise ConfigError(f"homography must be 3x3 (three rows of three numbers), got {value!r}")
    if not all(math.isfinite(v) for r in rows for v in r):
        raise ConfigError("homography entries must be finite numbers")
    a, b, c = rows
    det = (
        a[0] * (b[1] * c[2] - b[2] * c[1])
        - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
    )
    if abs(det) < 1e-12:
        raise ConfigError("homography is singular (determinant ~ 0); give an invertible 3x3 matrix")
    return (a, b, c)  # type: ignore[return-value]


@dataclass(frozen=True)
class StsConfig:
    """Settings for turning STS tactile frames into the unscaled wrench F~.

    Frames are ``(image_height, image_width, 3)`` uint8 (RGB or BGR: only the
    green channel, index 1 in both, is used). ``homography`` (3x3, row-major)
    maps raw camera pixels to rectified pixels and is applied first; the
    rectified image keeps the same size. A frame of another size is refused
    unless ``resize`` is True, in which case it is resized to the configured
    size before the homography.
    """

    name: str = "sim"
    image_width: int = IMAGE_WIDTH
    image_height: int = IMAGE_HEIGHT
    resize: bool = False
    homography: Homography | None = None
    border_px: int = 10
    # Marker detection: pixel is a dot pixel when green > Gaussian local mean + threshold_c.
    threshold_block: int = 25
    threshold_c: float = 2.0
    opening_px: int = 3
    min_area_px: int = 6
    max_area_px: int = 150
    # Reference and tracking.
    min_reference_markers: int = 50
    rereference_fraction: float = 0.8
    min_grid_regularity: float = 0.6
    min_dot_contrast: float = 12.0
    reference_match_px: float = 7.0
    deadband_px: float = 10.0
    track_radius_px: float = 5.0
    neighbours: int = 8
    outlier_std: float = 2.0
    outlier_min_px: float = 0.5
    lowpass_new: float = 0.7
    # Depth from marker spacing: depth = 1 - d0 / d, clipped below depth_min.
    depth_min: float = 0.0
    # The wrench's shear and torque leave out the pressing's magnification about the
    # rectified camera's principal point (None: the image centre); see backend.sts.wrench.
    perspective_correction: bool = True
    principal_point_px: tuple[float, float] | None = None
    # Contact flag hysteresis on the mean marker displacement (px) ...
    contact_on_px: float = 0.7
    contact_off_px: float = 0.25
    contact_frames: int = 4
    # ... or on the largest patch displacement (px, backend.sts.tracker.
    # patch_displacement; None: the mean alone). On after contact_patch_frames frames
    # above contact_patch_on_px; off once both signals stay under their off levels for
    # contact_frames frames.
    contact_patch_on_px: float | None = 0.8
    contact_patch_off_px: float = 0.4
    contact_patch_frames: int = 2
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "homography", _as_homography(self.homography))
        if self.image_width < 16 or self.image_height < 16:
            raise ConfigError(
                f"image size {self.image_width}x{self.image_height} is too small; "
                "width and height must be >= 16 px"
            )
        if self.threshold_block < 3 or self.threshold_block % 2 == 0:
            raise ConfigError(
                f"threshold_block must be an odd number >= 3, got {self.threshold_block}"
            )
        if 2 * self.border_px >= min(self.image_width, self.image_height):
            raise ConfigError(
                f"border_px {self.border_px} leaves no image; it must be < half of "
                f"min(width, height) = {min(self.image_width, self.image_height) // 2}"
            )
        if not 0 < self.min_area_px < self.max_area_px:
            raise ConfigError(
                f"need 0 < min_area_px < max_area_px, got {self.min_area_px}, {self.max_area_px}"
            )
        if not 0.0 < self.lowpass_new <= 1.0:
            raise ConfigError(f"lowpass_new must be in (0, 1], got {self.lowpass_new}")
        if not 0.0 <= self.rereference_fraction <= 1.0:
            raise ConfigError(
                f"rereference_fraction must be in [0, 1], got {self.rereference_fraction}"
            )
        if not 0.0 <= self.min_grid_regularity <= 1.0:
            raise ConfigError(
                f"min_grid_regularity must be in [0, 1], got {self.min_grid_regularity}"
            )
        if self.contact_off_px > self.contact_on_px:
            raise ConfigError(
                f"contact_off_px ({self.contact_off_px}) must not exceed contact_on_px "
                f"({self.contact_on_px})"
            )
        if self.contact_patch_on_px is not None and not (
            0.0 <= self.contact_patch_off_px <= self.contact_patch_on_px
        ):
            raise ConfigError(
                f"need 0 <= contact_patch_off_px ({self.contact_patch_off_px}) <= "
                f"contact_patch_on_px ({self.contact_patch_on_px}); or set "
                "contact_patch_on_px to None for the mean-displacement flag alone"
            )
        if self.neighbours < 1 or self.min_reference_markers <= self.neighbours:
            raise ConfigError(
                f"need 1 <= neighbours < min_reference_markers, got {self.neighbours}, "
                f"{self.min_reference_markers}"
            )
        for name in (
            "reference_match_px",
            "track_radius_px",
            "contact_frames",
            "contact_patch_frames",
            "opening_px",
        ):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("deadband_px", "outlier_std", "outlier_min_px"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{name} must be >= 0, got {getattr(self, name)}")
        pp = self.principal_point_px
        if pp is not None:
            try:
                point = tuple(float(v) for v in pp)
            except (TypeError, ValueError):
                point = ()
            if len(point) != 2 or not all(math.isfinite(v) for v in point):
                raise ConfigError(
                    f"principal_point_px must be two finite numbers (x, y) px or null "
                    f"(the image centre), got {pp!r}"
                )
            object.__setattr__(self, "principal_point_px", point)

    @property
    def principal_point(self) -> np.ndarray | None:
        """(2,) px point the perspective correction magnifies about; None when off."""
        if not self.perspective_correction:
            return None
        if self.principal_point_px is not None:
            return np.array(self.principal_point_px, float)
        return np.array([(self.image_width - 1) / 2, (self.image_height - 1) / 2])

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in px."""
        return (self.image_width, self.image_height)

    def replace(self, **changes: Any) -> StsConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        if self.homography is not None:
            out["homography"] = [list(r) for r in self.homography]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StsConfig:
        """Build from a dict (e.g. parsed JSON); unknown keys are refused by name."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown STS config keys {unknown}; valid keys: {sorted(known)}")
        return cls(**data)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> StsConfig:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError(f"STS config is not valid JSON: {exc}") from exc
        if not isinstance(data, dict):
            raise ConfigError("STS config JSON must be an object of field: value")
        return cls.from_dict(data)


PRESETS: dict[str, StsConfig] = {
    "sim": StsConfig(),
    "real": StsConfig(
        name="real",
        image_width=160,
        image_height=120,
        min_area_px=4,
        notes="160x120 real STS recordings; add the sensor's stored homography",
    ),
}


def preset(name: str) -> StsConfig:
    """The named preset; raises ConfigError listing the valid names."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown STS sensor preset {name!r}; valid: {sorted(PRESETS)}") from None


def preset_for_size(size: tuple[int, int] | None, *, resize: bool = False) -> StsConfig:
    """The one preset whose (width, height) px is ``size``.

    With none (or several) fitting: the ``sim`` preset when ``resize`` is set (frames
    are resized to it), else FrameFormatError naming the presets and their sizes.
    """
    fits = [c for c in PRESETS.values() if size is not None and c.size == tuple(size)]
    if len(fits) == 1:
        return fits[0]
    if resize:
        return PRESETS["sim"]
    sizes = ", ".join(f"{n} ({c.image_width}x{c.image_height})" for n, c in PRESETS.items())
    shown = "unknown size" if size is None else f"{size[0]}x{size[1]}"
    what = "no" if not fits else f"{len(fits)}"
    raise FrameFormatError(
        f"the recording's frames are {shown} and {what} sensor presets have that size; "
        f"valid presets: {sizes}; pass --sensor NAME, --config FILE (a JSON StsConfig), or "
        "--resize"
    )
