"""Settings of the simulated STS sensor (DESIGN.md section 4).

One frozen dataclass, validated on construction. Pixel quantities refer to the
212 x 120 sensor image (x to the right = tool +x, y down = tool +y); lengths in
m, stiffnesses in SI units. Colours are RGB 0-255.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

from sim.configs import ConfigError
from sim.contract import IMAGE_HEIGHT, IMAGE_WIDTH, STS_MODES
from sim.scene import MEMBRANE_GEOM, STS_CAMERA, TOOL_SITE

ForceSource = Literal["contact", "pad"]

#: Pa, shear modulus of the STS membrane's silicone gel: G ~ 0.17 MPa (E ~ 0.5 MPa,
#: Shore ~A15, nu ~ 0.5). With it the stuck patch's stiffness against the camera follows
#: the contact's own footprint every frame (Mindlin's bonded circular patch: shear
#: 8 G a / (2 - nu), twist 16 G a^3 / 3, ``a`` the footprint's equivalent radius; see
#: :meth:`sim.sts.deformation.DeformationModel.patch_stiffness`). The pad joints' shear
#: and twist springs are the whole finger's (membrane, 3-D printed housing and the
#: gripper mount it sits on, in series); the camera is fixed in the housing, so it sees
#: only the membrane's share of the pad's travel. Used by the "real-matched" optics
#: (:meth:`StsSimConfig.matched_to_real`).
MEMBRANE_SHEAR_MODULUS = 0.17e6
#: Poisson's ratio of the gel (nearly incompressible silicone)
MEMBRANE_POISSON = 0.5
#: Degrees, vertical field of view of the "real-matched" optics' board camera: 90 deg
#: across the 212 x 120 diagonal, 30.5 mm behind the membrane, so 3.9 px per mm there
#: and the 34 x 24 mm membrane fills the middle of the image with the housing's rim
#: around it, as in real STS footage (the model's XML camera has 36 deg, 6 px/mm).
REAL_MATCHED_FOVY_DEG = 53.0


@dataclass(frozen=True)
class StsSimConfig:
    """How the simulated STS turns a MuJoCo state into a (height, width, 3) RGB frame.

    Geometry: ``dot_cols`` x ``dot_rows`` dots at ``dot_pitch_px`` (at rest, seen by
    the camera), ``dot_radius_px`` across-radius at rest, centred in the image.
    Camera: ``camera_fovy_deg`` sets the compiled model's ``cam_fovy`` of ``camera``
    when the simulator is built (None = keep the model's, the XML's 36 deg); the scene
    render through the shared renderer then uses it too.
    Ray grid: ``ray_cols`` x ``ray_rows`` rays from the sensor camera through the
    image; objects up to ``ray_range_m`` beyond the membrane are seen;
    ``rays_on_membrane_only`` counts a hit only where the ray passes through the
    membrane's box (a wide-angle camera sees past its edge).
    Gel: ``foundation_modulus`` (N/m^3) of the Winkler layer; ``shear_stiffness``
    (N/m) and ``twist_stiffness`` (Nm/rad) of the stuck patch, None = the pad
    joints' spring stiffness in the model; or ``membrane_shear_modulus`` (Pa): the
    stuck patch's stiffness then follows each frame's footprint (Mindlin), never below
    the pad joints' springs (the camera sees at most the whole pad's travel);
    ``falloff_m`` width of the smooth decay
    of shear and twist outside the contact patch; ``dilation`` radial in-plane
    displacement per m of indentation; ``smoothing_m`` membrane smoothing of the
    indentation field (Gaussian sigma).
    Forces: ``force_source`` "contact" (``mj_contactForce`` on contacts of the
    membrane geom) or "pad" (the pad joints' spring forces).
    Image: LED-lit ``background`` with ``vignette`` (0-1 darkening at the corners),
    LED ring ``ring_colour`` of width ``ring_px``, ``dot_colour``; in tactile mode
    the scene shows with weight ``tactile_scene_alpha`` (0 skips the GL render), blurred
    by a Gaussian of ``tactile_scene_blur_px`` (0 = sharp: a camera focused on the
    membrane sees the housing's rim and the objects beyond as a glow), and the
    imprint brightens the lit gel by up to ``contact_shading`` (a fraction, reached
    smoothly over ``shading_depth_m`` of indentation); in
    visual mode the membrane adds ``visual_tint`` with weight ``visual_tint_alpha``
    and the dots show with weight ``visual_dot_alpha``; Gaussian ``noise`` (grey
    levels, std) and ``blur_sigma_px`` (0 = none).
    The class's own defaults are the "narrow" optics (:data:`STS_OPTICS`: the 36 deg
    XML camera and 200 dots, the twin's default until session 11); the twin's default
    preset, :data:`DEFAULT_STS_OPTICS`, is :meth:`matched_to_real` ("real-matched").
    ``mode_latency_frames``: 0 shows a mode change at the next frame, 1 one frame
    later (like the real LED link). ``seed`` seeds the image noise.
    """

    width: int = IMAGE_WIDTH
    height: int = IMAGE_HEIGHT
    camera: str = STS_CAMERA
    membrane_geom: str = MEMBRANE_GEOM
    tool_site: str = TOOL_SITE
    dot_cols: int = 20
    dot_rows: int = 10
    dot_pitch_px: float = 9.8
    dot_radius_px: float = 3.0
    camera_fovy_deg: float | None = None
    ray_cols: int = 36
    ray_rows: int = 20
    ray_range_m: float = 0.01
    rays_on_membrane_only: bool = False
    foundation_modulus: float = 1.2e7
    shear_stiffness: float | None = None
    twist_stiffness: float | None = None
    membrane_shear_modulus: float | None = None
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
    tactile_scene_blur_px: float = 0.0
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
        g = self.membrane_shear_modulus
        if g is not None:
            if not g > 0:
                raise ConfigError(f"membrane_shear_modulus must be > 0 Pa or None, got {g}")
            if self.shear_stiffness is not None or self.twist_stiffness is not None:
                raise ConfigError(
                    "set either membrane_shear_modulus (the patch's stiffness follows its "
                    "footprint) or shear_stiffness / twist_stiffness (fixed), not both"
                )
        if self.camera_fovy_deg is not None and not 0 < self.camera_fovy_deg < 180:
            raise ConfigError(
                f"camera_fovy_deg must be in (0, 180) deg or None (the model's), "
                f"got {self.camera_fovy_deg}"
            )
        for name in (
            "dilation",
            "smoothing_m",
            "noise",
            "blur_sigma_px",
            "ring_px",
            "tactile_scene_blur_px",
        ):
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

    @classmethod
    def matched_to_real(cls, **changes: object) -> StsSimConfig:
        """The "real-matched" optics, the twin's default: image-space deformation like
        real STS footage.

        What it changes against the class's defaults (the "narrow" preset), and why:
        with those the twin's dots moved 1.1-1.4 pitches (p95) where real footage moves
        0.26-0.57.

        - the camera: a wide-angle board camera, fovy 36 -> 53 deg
          (:data:`REAL_MATCHED_FOVY_DEG`, 3.9 px/mm at the membrane instead of 6), set
          on the compiled model, the XML untouched;
        - 150 dots at 8.6 px (15 x 10, radius 2.7 px; the processor measures 8.4-8.5
          px, within 20 % of the real sensor's 7.0-7.7 px, DESIGN.md section 4) where
          the default draws 200 at 9.8 px, a grid printed 2.2 mm apart;
        - a finer ray grid, 48 x 28, counted only where the rays pass through the
          membrane (the wide view sees past its edge);
        - the stuck patch's shear and twist stiffness against the camera are the
          membrane's own, from the gel's shear modulus
          (:data:`MEMBRANE_SHEAR_MODULUS` 0.17 MPa) and each frame's footprint
          (Mindlin's bonded disc: about 4.5 kN/m at a 5 mm footprint and 10 kN/m at
          the glass knob's 11 mm), instead of the pad joints' springs: those are the
          whole finger's compliance in series, and the camera sits in the housing and
          sees only the membrane's share;
        - the faint tactile scene out of focus (``tactile_scene_blur_px`` 4: its sharp
          housing edges would read as dots), so it is rendered at half resolution
          (:func:`sim.sts.scene_view.blurred_scale`).

        The mechanics the arm feels (pad springs, gel modulus) are unchanged: what was
        off was the optics (a narrow camera magnifying the membrane's motion) and how
        much of the finger's compliance the camera sees. Measured on the twin's tasks
        (``bench deformation --demos 20``, session 12): the 95th-percentile marker motion
        in contact is 0.34-0.58 pitch and the largest 0.65-0.99 (real footage
        0.26-0.57 and at most 0.7; the narrow optics 0.8-2.2 and 1.9-4.5), every
        reference marker is tracked in contact (the narrow optics lose 6-34 %), and
        the tracked shear follows the true one (correlation x 0.88-0.96, y 0.99-1.00).
        With a fixed 4.5 kN/m patch (session 11) the largest motion was 0.82-1.22
        pitch: a door that stalls makes the scripted demonstrator pull with 6-7 N of
        shear on the knob, and a fixed stiffness sized for a 5 mm footprint let the
        knob's 11 mm patch slide 1.5 mm under it.

        Force sensing, measured with the 7 Nm/rad hinge and the 12-step scripted press
        (session 12): ``experiment replay-fm --demos 20`` gives force-matched success
        100 % and plain 0 % in every task, a force-matched F~z error of 0.08-0.16 (the
        true force's 0.04-0.18), and the calibration's R^2 x 0.993, y 0.994, normal
        0.991, torque 0.968; ``bench sensor`` R^2 normal 0.988, shear x 0.985, shear y
        0.999, torque 0.974 (the shear readings leave out the pressing's
        magnification about the camera axis: :mod:`backend.sts.wrench`).

        changes: further fields to set on top of the preset (e.g. ``seed``).
        """
        preset: dict[str, object] = {
            "camera_fovy_deg": REAL_MATCHED_FOVY_DEG,
            "dot_cols": 15,
            "dot_rows": 10,
            "dot_pitch_px": 8.6,
            "dot_radius_px": 2.7,
            "ray_cols": 48,
            "ray_rows": 28,
            "rays_on_membrane_only": True,
            "membrane_shear_modulus": MEMBRANE_SHEAR_MODULUS,
            "tactile_scene_blur_px": 4.0,
        }
        preset.update(changes)
        return cls(**preset)  # type: ignore[arg-type]


#: The twin's named STS optics presets: name -> a function of field changes giving the
#: config. "real-matched" is :meth:`StsSimConfig.matched_to_real` (see its docstring);
#: "narrow" is :class:`StsSimConfig`'s own defaults (the twin's optics until session 11:
#: the 36 deg XML camera and 200 dots, whose 95th-percentile motion in contact is
#: 0.8-2.2 pitches where real ones move 0.26-0.57).
STS_OPTICS: dict[str, Callable[..., StsSimConfig]] = {
    "real-matched": StsSimConfig.matched_to_real,
    "narrow": StsSimConfig,
}
#: The preset of a twin that names none and finds no $STS_STUDIO_STS_OPTICS
DEFAULT_STS_OPTICS = "real-matched"
#: Names presets had before: a stored record that says one of these means the new name
#: (an experiment run recorded "default" for what is now "narrow")
RENAMED_STS_OPTICS = {"default": "narrow"}
#: Environment variable naming the optics preset of twins whose config names none
#: (set by ``sts-studio --sts-optics NAME``, inherited by the jobs it starts).
STS_OPTICS_ENV = "STS_STUDIO_STS_OPTICS"


def check_sts_optics(name: str) -> str:
    """Return ``name`` if it names an STS optics preset, else raise ConfigError listing them."""
    if name not in STS_OPTICS:
        valid = ", ".join(STS_OPTICS)
        if name in RENAMED_STS_OPTICS:
            raise ConfigError(
                f"the STS optics preset {name!r} is now called "
                f"{RENAMED_STS_OPTICS[name]!r} (the twin's default is "
                f"{DEFAULT_STS_OPTICS!r}); valid presets: {valid}"
            )
        raise ConfigError(f"unknown STS optics preset {name!r}; valid presets: {valid}")
    return name


def default_sts_optics() -> str:
    """The preset of twins that name none: $STS_STUDIO_STS_OPTICS (ConfigError for an
    invalid one, listing the valid names), else :data:`DEFAULT_STS_OPTICS`."""
    return check_sts_optics(os.environ.get(STS_OPTICS_ENV) or DEFAULT_STS_OPTICS)


def recorded_sts_optics(name: str) -> str:
    """The current name of a preset as a stored record gives it (a former name mapped
    through :data:`RENAMED_STS_OPTICS`)."""
    return RENAMED_STS_OPTICS.get(name, name)


def sts_optics_config(name: str, **changes: object) -> StsSimConfig:
    """The STS config of optics preset ``name`` with ``changes`` on top (ConfigError for an
    unknown name, listing the valid ones)."""
    return STS_OPTICS[check_sts_optics(name)](**changes)


def check_mode(mode: str) -> str:
    """Return ``mode`` if it is a valid STS mode, else raise ConfigError naming the valid ones."""
    if mode not in STS_MODES:
        raise ConfigError(f"unknown STS mode {mode!r}; valid modes: {', '.join(STS_MODES)}")
    return mode
