"""Membrane deformation: ray-grid footprint, Winkler indentation, dot displacements.

Per frame (all lengths m, tool frame, membrane rest plane z = 0):

1. gap field h (R,) from ``mj_multiRay``: rays from the sensor camera through a
   coarse grid of membrane points, robot geoms excluded; h = tool z of the first hit
   (< 0 where the object is pushed into the rest plane), +inf where nothing is within
   ``ray_range_m`` beyond the membrane;
2. elastic-foundation (Winkler) solve: the indenter depth d with
   ``k_w * A * sum(max(0, d - h)) = F_n`` gives the indentation w = max(0, d - h)
   (so the indented volume is F_n / k_w, whatever the object's shape);
3. dots: indentation (smoothed by the membrane) moves a dot toward the camera by w;
   in plane the stuck patch shifts by F_t / k_t and turns by tau / k_theta about the
   contact centre, with a Gaussian falloff of width ``falloff_m`` outside the
   footprint; shear saturates at mu F_n (slip); a radial dilation ``dilation * w``
   pushes dots away from the contact centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.sts.config import StsSimConfig
from sim.sts.forces import PadWrench
from sim.sts.geometry import SensorGeometry

DILATION_CORE_M = 0.001
#: Shear at or above this fraction of mu F_n counts as slipping (sliding friction in
#: the solver settles a little below the static cap).
SLIP_FRACTION = 0.95


def winkler_depth(gap: np.ndarray, force: float, modulus: float, cell_area: float) -> float:
    """Indenter depth d (m) with ``modulus * cell_area * sum(max(0, d - gap)) = force``.

    gap: (R,) m, finite entries only take part. Returns -inf when force <= 0 or no gap
    is finite (nothing indents).
    """
    h = np.sort(gap[np.isfinite(gap)])
    if force <= 0 or len(h) == 0:
        return -np.inf
    target = force / (modulus * cell_area)
    k = np.arange(1, len(h) + 1)
    d = (target + np.cumsum(h)) / k
    nxt = np.append(h[1:], np.inf)
    ok = np.flatnonzero(d <= nxt)
    return float(d[ok[0]])


@dataclass(frozen=True)
class Deformation:
    """One frame's membrane state (see module docstring for frames and units)."""

    gap: np.ndarray
    indentation: np.ndarray
    footprint: np.ndarray
    depth: float
    centre: np.ndarray
    dots_m: np.ndarray
    dots_px: np.ndarray
    dots_radius_px: np.ndarray
    shear_used: np.ndarray
    twist_rad: float
    slipping: bool


class DeformationModel:
    """Static ray grid, dot grid and kernels for one sensor; :meth:`solve` per frame."""

    def __init__(
        self,
        model: mujoco.MjModel,
        geo: SensorGeometry,
        config: StsSimConfig,
        stiffness: tuple[float, float],
    ):
        """stiffness: (shear N/m, twist Nm/rad) of the stuck patch."""
        self.model = model
        self.stiffness = stiffness
        self.geo = geo
        self.config = config
        c = config
        # ray grid over the visible membrane, in px then back onto the rest plane
        us = np.linspace(0.0, c.width - 1.0, c.ray_cols)
        vs = np.linspace(0.0, c.height - 1.0, c.ray_rows)
        gu, gv = np.meshgrid(us, vs)
        self.ray_px = np.column_stack((gu.ravel(), gv.ravel()))
        self.cells = geo.unproject_to_membrane(self.ray_px)
        self.ray_dirs_tool = geo.rays_tool(self.ray_px)
        cam_to_plane = np.linalg.norm(self.cells - geo.cam_in_tool_pos, axis=1)
        self.cutoff = float(cam_to_plane.max() + c.ray_range_m)
        step_x = (self.cells[1, 0] - self.cells[0, 0]) if c.ray_cols > 1 else 1.0
        step_y = self.cells[c.ray_cols, 1] - self.cells[0, 1]
        self.cell_area = abs(float(step_x * step_y))
        self.cell_step = float(max(abs(step_x), abs(step_y)))
        self.geomgroup = geo.ray_geomgroup(model)
        self._geomid = np.zeros(len(self.cells), np.int32)
        self._dist = np.zeros(len(self.cells))
        # dot grid: regular in px at rest, on the rest membrane plane
        x0 = (c.width - 1 - (c.dot_cols - 1) * c.dot_pitch_px) / 2
        y0 = (c.height - 1 - (c.dot_rows - 1) * c.dot_pitch_px) / 2
        dx, dy = np.meshgrid(
            x0 + c.dot_pitch_px * np.arange(c.dot_cols), y0 + c.dot_pitch_px * np.arange(c.dot_rows)
        )
        self.dots_rest_px = np.column_stack((dx.ravel(), dy.ravel()))
        self.dots_rest = geo.unproject_to_membrane(self.dots_rest_px)[:, :2]
        d2 = ((self.dots_rest[:, None, :] - self.cells[None, :, :2]) ** 2).sum(-1)
        sigma = max(c.smoothing_m, 0.5 * self.cell_step)
        smooth = np.exp(-d2 / (2 * sigma**2))
        self.smooth = smooth / smooth.sum(1, keepdims=True)
        # patch weight: distance from a dot to the nearest footprint cell, beyond half a cell
        dist = np.maximum(np.sqrt(d2) - 0.5 * self.cell_step, 0.0)
        self.falloff = np.exp(-((dist / c.falloff_m) ** 2))

    def gap(self, data: mujoco.MjData) -> np.ndarray:
        """(R,) m tool-z of the first non-robot surface along each ray; +inf for none."""
        trot = data.site_xmat[self.geo.site_id].reshape(3, 3)
        cam_world = data.cam_xpos[self.geo.camera_id]
        vec = (self.ray_dirs_tool @ trot.T).ravel()
        mujoco.mj_multiRay(
            self.model, data, cam_world, vec, self.geomgroup, 1, -1,
            self._geomid, self._dist, None, len(self.cells), self.cutoff,
        )  # fmt: skip
        hit = (self._geomid >= 0) & (self._dist >= 0) & (self._dist <= self.cutoff)
        z = self.geo.cam_in_tool_pos[2] + self._dist * self.ray_dirs_tool[:, 2]
        return np.where(hit, z, np.inf)

    def solve(self, data: mujoco.MjData, wrench: PadWrench) -> Deformation:
        c = self.config
        gap = self.gap(data)
        fn = wrench.normal
        if fn > 0 and not np.isfinite(gap).any():
            # touched outside the rays' view (e.g. at the rim): a default round indenter
            rel = self.cells[:, :2] - wrench.centre[:2]
            gap = (rel**2).sum(1) / (2 * c.default_radius_m)
        depth = winkler_depth(gap, fn, c.foundation_modulus, self.cell_area)
        ind = np.maximum(depth - gap, 0.0) if np.isfinite(depth) else np.zeros(len(gap))
        foot = ind > 0
        if foot.any():
            centre = (ind[:, None] * self.cells[:, :2]).sum(0) / ind.sum()
            patch = self.falloff[:, foot].max(1)
        else:
            centre = wrench.centre[:2].copy()
            patch = np.zeros(len(self.dots_rest))
        w = self.smooth @ ind
        shear = np.asarray(wrench.shear, float).copy()
        cap = wrench.friction * fn
        mag = float(np.linalg.norm(shear))
        slipping = bool(fn > 0 and mag >= SLIP_FRACTION * cap)
        if mag > cap:
            shear *= cap / mag
        if not foot.any():
            shear[:] = 0.0
        k_t, k_th = self.stiffness
        theta = wrench.torque_z / k_th if foot.any() else 0.0
        rel = self.dots_rest - centre
        ang = theta * patch
        cos, sin = np.cos(ang), np.sin(ang)
        rot = np.column_stack(
            (cos * rel[:, 0] - sin * rel[:, 1], sin * rel[:, 0] + cos * rel[:, 1])
        )
        radial = rel / np.sqrt((rel**2).sum(1) + DILATION_CORE_M**2)[:, None]
        xy = centre + rot + patch[:, None] * (shear / k_t) + (c.dilation * w)[:, None] * radial
        pts = np.column_stack((xy, -w))
        px, cam_depth = self.geo.project(pts)
        radius = c.dot_radius_px * self.geo.standoff_m / cam_depth
        return Deformation(
            gap=gap.reshape(c.ray_rows, c.ray_cols),
            indentation=ind.reshape(c.ray_rows, c.ray_cols),
            footprint=foot.reshape(c.ray_rows, c.ray_cols),
            depth=float(ind.max()) if foot.any() else 0.0,
            centre=np.array([centre[0], centre[1], 0.0]),
            dots_m=pts,
            dots_px=px,
            dots_radius_px=radius,
            shear_used=shear,
            twist_rad=float(theta),
            slipping=slipping,
        )
