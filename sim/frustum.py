"""Skip what a camera cannot see before MuJoCo draws it.

In software GL (llvmpipe, what this project's machines render with) an
``mjr_render`` costs mostly the geoms it is given and less the pixels: the twin's 36
primitives took 2.1 ms at 212 x 120 and an empty scene 0.3 ms; the STS camera's 17
visible ones take 1.3 ms with the read-back, 0.9 ms at half the resolution, and the
floor plane alone took 0.5 ms until its render grid was coarsened. Many lie outside a small camera's view (the STS camera looks out of the
fingertip and never sees the arm behind it), and GL clips them only after it has
shaded their vertices. :func:`update_scene` builds the scene without the model geoms
whose bounding spheres lie wholly outside the camera's view frustum. Such a geom adds
no pixel (shadows and reflections are off for these renders), so the image is
bit-identical; ``tests/sim/test_frustum.py`` checks that on rendered episodes.
"""

from __future__ import annotations

import mujoco
import numpy as np

_PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)
_ALL = int(mujoco.mjtCatBit.mjCAT_ALL)


def outside(
    model: mujoco.MjModel, data: mujoco.MjData, cam: mujoco.MjvGLCamera, aspect: float
) -> np.ndarray:
    """(ngeom,) bool: the model geoms whose bounding sphere (``geom_rbound``; a plane's
    from its half-sizes, an infinite plane never) lies wholly outside the perspective
    frustum of ``cam`` drawn at ``aspect`` = width / height."""
    near, far = float(cam.frustum_near), float(cam.frustum_far)
    bottom, top = float(cam.frustum_bottom), float(cam.frustum_top)
    half_w = (
        0.5 * float(cam.frustum_width) if cam.frustum_width > 0 else 0.5 * (top - bottom) * aspect
    )
    left, right = float(cam.frustum_center) - half_w, float(cam.frustum_center) + half_w
    f0, f1, f2 = (float(v) for v in cam.forward)
    u0, u1, u2 = (float(v) for v in cam.up)
    # the camera's axes as rows: forward, right (forward x up), up
    axes = np.array(
        ((f0, f1, f2), (f1 * u2 - f2 * u1, f2 * u0 - f0 * u2, f0 * u1 - f1 * u0), (u0, u1, u2))
    )
    d, x, y = axes @ (data.geom_xpos - np.asarray(cam.pos, float)).T
    radius = model.geom_rbound.astype(float)
    plane = model.geom_type == _PLANE
    if plane.any():
        size = model.geom_size[plane, :2]
        finite = (size > 0).all(1)
        radius[plane] = np.where(finite, np.hypot(size[:, 0], size[:, 1]), np.inf)
    out = (d < near - radius) | (d > far + radius)
    # each side plane passes through the eye: inside is a * offset + b * d >= 0
    for offset, a, b in ((x, near, -left), (x, -near, right), (y, near, -bottom), (y, -near, top)):
        out |= (a * offset + b * d) / float(np.hypot(a, b)) < -radius
    # a geom of unknown extent (rbound 0 that is not a plane) is always drawn
    out &= radius > 0
    return out


def update_scene(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    option: mujoco.MjvOption,
    camera: mujoco.MjvCamera,
    scene: mujoco.MjvScene,
    width: int,
    height: int,
) -> int:
    """``mjv_updateScene`` for a mono perspective view of ``width`` x ``height``
    without the geoms the camera cannot see; returns how many it left out.

    The camera is the two eyes' average (as ``mjr_render`` draws a mono view). The
    left-out geoms are moved, for the second update only, into a geom group that
    ``option`` hides, and put back before this returns. Stereo or orthographic views,
    or an option that hides no group, are updated in full.
    """
    mujoco.mjv_updateScene(model, data, option, None, camera, _ALL, scene)
    if scene.stereo != mujoco.mjtStereo.mjSTEREO_NONE:
        return 0
    hidden = np.flatnonzero(np.asarray(option.geomgroup) == 0)
    cam = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
    if cam.orthographic or not len(hidden):
        return 0
    out = outside(model, data, cam, width / max(height, 1))
    out &= np.asarray(option.geomgroup)[np.clip(model.geom_group, 0, 5)] != 0
    n = int(out.sum())
    if n:
        groups = model.geom_group
        saved = groups[out].copy()
        groups[out] = int(hidden[0])
        try:
            mujoco.mjv_updateScene(model, data, option, None, camera, _ALL, scene)
        finally:
            groups[out] = saved
    return n
