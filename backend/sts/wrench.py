"""The unscaled wrench F~ and the contact flag (DESIGN.md section 5, steps 8-9).

Sign conventions (rectified image frame: x to the right, y down):

- ``Fx``, ``Fy``: mean marker displacement in px along image +x / +y;
- ``Fz``: mean per-marker depth (dimensionless, ``1 - d0 / d``); positive when
  the membrane is pressed in (toward the camera);
- ``tau_z``: mean tangential displacement in px about the contact centre,
  ``(r_x d_y - r_y d_x) / |r|`` with ``r`` from the centre to the marker's
  reference position and ``d`` its displacement. Positive for rotation from
  +x toward +y: clockwise as the image is displayed (y down), i.e. positive
  about the +z axis of the right-handed image frame (x right, y down, z into
  the image, away from the camera). Note that ``Fz`` is positive for pressing
  toward the camera, along -z of that frame: each sign is stated per axis.

Pressing is not shear: a membrane point pushed toward the camera by ``dz`` is seen
magnified by ``Z0 / (Z0 - dz)`` about the camera's principal point (the depth
measure's ``1 - d0 / d`` is ``dz / Z0``; see :mod:`backend.sts.depth`), so a press
away from the image centre moves its markers outward in the image with no shear at
all. With a principal point given, that motion, ``(r - c) s / (1 - s)`` for a marker
at reference ``r`` with depth ``s``, is taken out of the displacement before ``Fx``,
``Fy`` and ``tau_z``. On a wide-angle STS (3.9 px/mm) it outweighs a stuck patch's
shear: measured on the twin's real-matched optics, the correlation of ``Fx`` with the
true shear force in the scripted flat-handle demos rose from 0.41 and -0.48 to 0.95
and 0.88 with it, and ``bench sensor``'s shear-x R^2 from 0.947 to 0.985.

The simulated sensor (sim/sts) maps tool-frame axes onto these image axes.
"""

from __future__ import annotations

import numpy as np

#: Marker positions closer than this to the contact centre (px) add no torque.
MIN_LEVER_PX = 1.0
#: Depth beyond which the perspective correction does not extrapolate (half the
#: camera's standoff; a gel is thinner than that)
MAX_PERSPECTIVE_DEPTH = 0.5


def perspective_motion(
    reference: np.ndarray, depth: np.ndarray, principal: np.ndarray
) -> np.ndarray:
    """(M, 2) px image motion of markers pushed toward a pinhole camera by ``depth``
    (dimensionless, ``dz / Z0``), about the ``principal`` point (2,) px: the pressing's
    magnification, not shear."""
    s = np.clip(depth, -MAX_PERSPECTIVE_DEPTH, MAX_PERSPECTIVE_DEPTH)
    return (reference - principal) * (s / (1.0 - s))[:, None]


def contact_centre(
    reference: np.ndarray, displacement: np.ndarray, depth: np.ndarray
) -> np.ndarray:
    """(2,) px contact centre: depth-weighted mean of reference positions.

    Falls back to the displacement-magnitude-weighted mean when no marker has
    depth (pure shear or twist), and to the marker centroid when nothing moved.
    """
    w = np.clip(depth, 0.0, None)
    total = float(w.sum())
    if total <= 1e-9:
        w = np.linalg.norm(displacement, axis=1)
        total = float(w.sum())
    if total <= 1e-9:
        return reference.mean(axis=0) if len(reference) else np.zeros(2)
    return (w[:, None] * reference).sum(axis=0) / total


def compute_wrench(
    reference: np.ndarray,
    displacement: np.ndarray,
    depth: np.ndarray,
    principal: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """F~ = (Fx px, Fy px, Fz dimensionless, tau_z px) and the (2,) px contact centre.

    reference, displacement: (M, 2) px; depth: (M,) dimensionless. principal: (2,) px,
    the camera's principal point: the pressing's magnification about it is taken out
    of the displacement first (see the module docstring); None keeps it in.
    """
    if len(reference) == 0:
        return np.zeros(4), np.zeros(2)
    if principal is not None:
        displacement = displacement - perspective_motion(reference, depth, principal)
    fx, fy = displacement.mean(axis=0)
    fz = float(depth.mean())
    centre = contact_centre(reference, displacement, depth)
    r = reference - centre
    lever = np.sqrt(np.einsum("ij,ij->i", r, r))
    cross = r[:, 0] * displacement[:, 1] - r[:, 1] * displacement[:, 0]
    tang = np.zeros(len(r))
    far = lever >= MIN_LEVER_PX
    tang[far] = cross[far] / lever[far]
    return np.array([fx, fy, fz, tang.mean()]), centre


class ContactFlag:
    """Hysteresis on the mean marker displacement magnitude (px), and optionally on the
    largest patch displacement (px, :func:`backend.sts.tracker.patch_displacement`).

    On after ``frames`` consecutive frames with the mean above ``on_px``, or after
    ``patch_frames`` consecutive frames with the patch displacement above
    ``patch_on_px`` (None: no patch signal); off after ``frames`` consecutive frames
    with the mean below ``off_px`` and the patch displacement below ``patch_off_px``.

    The mean alone (DESIGN.md section 5) comes late at a light first touch: on the
    twin's real-matched optics a 2-3 N touch moves the dots 0.4-0.55 px on average over
    the membrane and the flag came 6-9 frames after it; the patch of dots under the
    touch moves 1-4 px in its first frame.
    """

    def __init__(
        self,
        on_px: float,
        off_px: float,
        frames: int,
        patch_on_px: float | None = None,
        patch_off_px: float = 0.0,
        patch_frames: int = 2,
    ):
        self.on_px = on_px
        self.off_px = off_px
        self.frames = frames
        self.patch_on_px = patch_on_px
        self.patch_off_px = patch_off_px
        self.patch_frames = patch_frames
        self.reset()

    def reset(self) -> None:
        self.active = False
        self._run = 0
        self._patch_run = 0

    def update(self, mean_displacement_px: float, patch_px: float = 0.0) -> bool:
        patch_on = self.patch_on_px
        if self.active:
            quiet = mean_displacement_px < self.off_px and (
                patch_on is None or patch_px < self.patch_off_px
            )
            self._run = self._run + 1 if quiet else 0
            if self._run >= self.frames:
                self.active, self._run, self._patch_run = False, 0, 0
        else:
            self._run = self._run + 1 if mean_displacement_px > self.on_px else 0
            self._patch_run = (
                self._patch_run + 1 if patch_on is not None and patch_px > patch_on else 0
            )
            if self._run >= self.frames or (
                patch_on is not None and self._patch_run >= self.patch_frames
            ):
                self.active, self._run, self._patch_run = True, 0, 0
        return self.active
