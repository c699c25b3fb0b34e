"""Membrane deformation: ray-grid footprint, Winkler indentation, dot displacements.

Per frame (all lengths m, tool frame, membrane rest plane z = 0):

1. gap field h (R,) from ``mj_multiRay``: rays from the sensor camera through a
   coarse grid of membrane points, robot geoms excluded; h = tool z of the first hit
   (< 0 where the object is pushed into the rest plane), +inf where nothing is within
   ``ray_range_m`` beyond the membrane (or, with ``rays_on_membrane_only``, where the
   ray passes outside the membrane);
2. elastic-foundation (Winkler) solve: the indenter depth d with
   ``k_w * A * sum(max(0, d - h)) = F_n`` gives the indentation w = max(0, d - h)
   (so the indented volume is F_n / k_w, whatever the object's shape);
3. dots: indentation (smoothed by the membrane) moves a dot toward the camera by w;
   in plane the stuck patch shifts by F_t / k_t and turns by tau / k_theta about the
   contact centre, with a Gaussian falloff of width ``falloff_m`` outside the
   footprint; shear saturates at mu F_n (slip); a radial dilation ``dilation * w``
   pushes dots away from the contact centre.

The model is total: every state gives finite dots in front of the camera. The gel is
``thickness`` deep (the pad's normal travel in the model, at most half the camera's
standoff): beyond ``KNEE`` of it a cell stiffens without bound, as a gel bottoming out
on its window does, so no indentation reaches the thickness however hard or small the
contact; the stuck patch shears at most the pad's lateral travel and twists at most its
twist range. Where one of these bounds acts, :attr:`Deformation.saturated` names it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.sts.config import MEMBRANE_POISSON, StsSimConfig
from sim.sts.forces import PadWrench
from sim.sts.geometry import SensorGeometry

DILATION_CORE_M = 0.001
#: Fraction of the gel's thickness up to which it is a linear Winkler foundation.
KNEE = 0.75
#: Bisection steps of the stiffened solve (the bracket shrinks below 1e-15 of the gel).
BISECTION_STEPS = 50
#: Gel bounds used when the model's pad joints are not limited: thickness (m), lateral
#: travel (m), twist (rad).
DEFAULT_GEL = (0.006, 0.007, 0.35)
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


def foundation_load(w: np.ndarray, thickness: float) -> np.ndarray:
    """Cell load per unit modulus and area (m) at indentation ``w`` (m) of a gel
    ``thickness`` deep: ``w`` up to ``KNEE * thickness``, then stiffening smoothly (same
    slope at the knee) and without bound as ``w`` reaches the thickness."""
    knee = KNEE * thickness
    over = np.maximum(w - knee, 0.0)
    room = np.maximum(thickness - w, 0.0)
    with np.errstate(divide="ignore"):
        extra = np.where(room > 0, over**2 / np.where(room > 0, room, 1.0), np.inf)
    return np.where(w > knee, w + extra, w)


def bounded_winkler_depth(
    gap: np.ndarray, force: float, modulus: float, cell_area: float, thickness: float
) -> tuple[float, bool]:
    """(indenter depth d m, saturated) of the Winkler solve with a gel ``thickness`` deep.

    Where the linear solve (:func:`winkler_depth`) keeps every cell below the knee it is
    the answer; otherwise d solves ``modulus * cell_area * sum(foundation_load(d - gap))
    = force`` (bisection), so that every indentation d - gap stays below ``thickness``.
    """
    depth = winkler_depth(gap, force, modulus, cell_area)
    h = gap[np.isfinite(gap)]
    if not np.isfinite(depth) or depth - h.min() <= KNEE * thickness:
        return depth, False
    target = force / (modulus * cell_area)
    lo, hi = float(h.min()), min(depth, float(h.min()) + thickness)
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if foundation_load(np.maximum(mid - h, 0.0), thickness).sum() < target:
            lo = mid
        else:
            hi = mid
    return lo, True


def gel_bounds(model: mujoco.MjModel, geo: SensorGeometry) -> tuple[float, float, float]:
    """(thickness m, lateral travel m, twist rad) of the gel: the travel of the pad's
    normal, shear and twist joints in ``model`` (:data:`DEFAULT_GEL` for a joint that has
    no limit), the thickness at most half the camera's standoff."""

    def travel(name: str, default: float, one_sided: bool = False) -> float:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0 or not model.jnt_limited[jid]:
            return default
        lo, hi = (float(x) for x in model.jnt_range[jid])
        out = -lo if one_sided else min(-lo, hi)
        return out if out > 0 else default

    thickness = travel("sts_pad_z", DEFAULT_GEL[0], one_sided=True)
    lateral = min(travel("sts_pad_x", DEFAULT_GEL[1]), travel("sts_pad_y", DEFAULT_GEL[1]))
    twist = travel("sts_pad_twist", DEFAULT_GEL[2])
    return min(thickness, 0.5 * geo.standoff_m), lateral, twist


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
    saturated: tuple[str, ...] = ()  # bounds that acted: "force", "indentation", "shear", "twist"


class DeformationModel:
    """Static ray grid, dot grid and kernels for one sensor; :meth:`solve` per frame."""

    def __init__(
        self,
        model: mujoco.MjModel,
        geo: SensorGeometry,
        config: StsSimConfig,
        stiffness: tuple[float, float],
    ):
        """stiffness: (shear N/m, twist Nm/rad) of the stuck patch (with the config's
        ``membrane_shear_modulus``, the least: see :meth:`patch_stiffness`)."""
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
        # a wide-angle camera sees past the membrane's edge: with rays_on_membrane_only,
        # only rays through the membrane (its box's half-extents in the tool plane) can
        # find an object that indents it
        half = model.geom_size[geo.membrane_id][:2]
        self.on_membrane = (
            (np.abs(self.cells[:, :2]) <= half).all(axis=1)
            if c.rays_on_membrane_only
            else np.ones(len(self.cells), bool)
        )
        self.geomgroup = geo.ray_geomgroup(model)
        # only the rays that can count are cast (the real-matched camera: 660 of 1344)
        self._cast = np.flatnonzero(self.on_membrane)
        self._cast_dirs = np.ascontiguousarray(self.ray_dirs_tool[self._cast])
        self._geomid = np.zeros(len(self._cast), np.int32)
        self._dist = np.zeros(len(self._cast))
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
        # per cell, rows of the two: a frame's footprint (a few per cent of the cells)
        # picks its rows instead of striding through every cell's column
        self._smooth_by_cell = np.ascontiguousarray(self.smooth.T)
        self._falloff_by_cell = np.ascontiguousarray(self.falloff.T)
        self.thickness, self.lateral_travel, self.twist_travel = gel_bounds(model, geo)

    def patch_stiffness(self, foot: np.ndarray, centre: np.ndarray) -> tuple[float, float]:
        """(shear N/m, twist Nm/rad) of the stuck patch over footprint ``foot`` (R,) bool
        about ``centre`` (2,) m.

        Without ``membrane_shear_modulus`` in the config: :attr:`stiffness`, fixed. With
        it (G, Poisson's ratio :data:`sim.sts.config.MEMBRANE_POISSON`): Mindlin's bonded
        circular patch, shear ``8 G a / (2 - nu)`` with ``a`` the radius of a disc of the
        footprint's area, twist ``16 G b^3 / 3`` with ``b`` that of a disc of its polar
        moment about ``centre`` (a strip twists stiffer than a disc of its area), each
        at least :attr:`stiffness` (the pad joints' springs: the membrane is in series
        with the rest of the finger, so the camera never sees more than the pad's travel).
        """
        g = self.config.membrane_shear_modulus
        if g is None or not foot.any():
            return self.stiffness
        cells = self.cells[foot, :2]
        area = len(cells) * self.cell_area
        a = np.sqrt(area / np.pi)
        # each cell's own polar moment (a square's s^4 / 6) keeps one cell's above zero
        polar = float(((cells - centre) ** 2).sum()) * self.cell_area + len(cells) * (
            self.cell_area**2 / 6
        )
        b = (2 * polar / np.pi) ** 0.25
        k_t = 8 * g * a / (2 - MEMBRANE_POISSON)
        k_th = 16 * g * b**3 / 3
        return max(float(k_t), self.stiffness[0]), max(float(k_th), self.stiffness[1])

    def gap(self, data: mujoco.MjData) -> np.ndarray:
        """(R,) m tool-z of the first non-robot surface along each ray; +inf for none."""
        trot = data.site_xmat[self.geo.site_id].reshape(3, 3)
        cam_world = data.cam_xpos[self.geo.camera_id]
        vec = (self._cast_dirs @ trot.T).ravel()
        z = np.full(len(self.cells), np.inf)  # a ray not cast sees nothing
        if len(self._cast):
            mujoco.mj_multiRay(
                self.model, data, cam_world, vec, self.geomgroup, 1, -1,
                self._geomid, self._dist, None, len(self._cast), self.cutoff,
            )  # fmt: skip
            hit = (self._geomid >= 0) & (self._dist >= 0) & (self._dist <= self.cutoff)
            hit &= np.isfinite(self._dist)
            rays = self._cast[hit]
            z[rays] = self.geo.cam_in_tool_pos[2] + self._dist[hit] * self.ray_dirs_tool[rays, 2]
        return z

    def solve(self, data: mujoco.MjData, wrench: PadWrench) -> Deformation:
        c = self.config
        saturated: list[str] = []
        gap = self.gap(data)
        fn = wrench.normal
        force_ok = bool(np.all(np.isfinite(wrench.force)))
        if not force_ok:
            fn = 0.0  # not a physical state: draw the rest membrane and say so
            saturated.append("force")
        wc = np.asarray(wrench.centre, float)[:2]
        wc = wc if np.all(np.isfinite(wc)) else np.zeros(2)
        if fn > 0 and not np.isfinite(gap).any():
            # touched outside the rays' view (e.g. at the rim): a default round indenter
            rel = self.cells[:, :2] - wc
            gap = (rel**2).sum(1) / (2 * c.default_radius_m)
        depth, bottomed = bounded_winkler_depth(
            gap, fn, c.foundation_modulus, self.cell_area, self.thickness
        )
        if bottomed:
            saturated.append("indentation")
        ind = np.maximum(depth - gap, 0.0) if np.isfinite(depth) else np.zeros(len(gap))
        ind = np.where(np.isfinite(ind), ind, 0.0)  # rays that saw nothing
        foot = ind > 0
        if foot.any():
            centre = (ind[:, None] * self.cells[:, :2]).sum(0) / ind.sum()
            cells = np.flatnonzero(foot)
            patch = self._falloff_by_cell[cells].max(0)
            w = ind[cells] @ self._smooth_by_cell[cells]  # the other cells' ind is 0
        else:
            centre = wc.copy()
            patch = np.zeros(len(self.dots_rest))
            w = np.zeros(len(self.dots_rest))
        shear = np.asarray(wrench.shear, float).copy() if force_ok else np.zeros(2)
        friction = wrench.friction if np.isfinite(wrench.friction) else 0.0
        cap = friction * fn
        mag = float(np.linalg.norm(shear))
        slipping = bool(fn > 0 and mag >= SLIP_FRACTION * cap)
        if mag > cap:
            shear *= cap / mag
        if not foot.any():
            shear[:] = 0.0
        k_t, k_th = self.patch_stiffness(foot, centre)
        shift = shear / k_t
        travel = float(np.linalg.norm(shift))
        if travel > self.lateral_travel:  # the gel shears no further than the pad can
            shift *= self.lateral_travel / travel
            saturated.append("shear")
        tz = wrench.torque_z if np.isfinite(wrench.torque_z) else 0.0
        theta = tz / k_th if foot.any() else 0.0
        if abs(theta) > self.twist_travel:
            theta = float(np.copysign(self.twist_travel, theta))
            saturated.append("twist")
        rel = self.dots_rest - centre
        ang = theta * patch
        cos, sin = np.cos(ang), np.sin(ang)
        rot = np.column_stack(
            (cos * rel[:, 0] - sin * rel[:, 1], sin * rel[:, 0] + cos * rel[:, 1])
        )
        radial = rel / np.sqrt((rel**2).sum(1) + DILATION_CORE_M**2)[:, None]
        xy = centre + rot + patch[:, None] * shift + (c.dilation * w)[:, None] * radial
        pts = np.column_stack((xy, -w))
        px, cam_depth = self.geo.project(pts)
        # w < thickness <= standoff / 2 keeps every dot at least half the standoff away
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
            saturated=tuple(dict.fromkeys(saturated)),
        )
