"""The simulated STS under the twin's impedance control, read by backend/sts's pipeline.

Signs (documented in sim.sts.simulator): F~x, F~y follow the force the object exerts
on the pad along tool x, y (moving the tool +x against a stuck object gives a force
-x on the pad, so F~x < 0); F~z grows with the pressing force; tau~z follows the
object's torque on the pad about tool +z (twisting the tool +z gives tau~z < 0).
"""

from __future__ import annotations

import numpy as np
import pytest

PRESS = 0.010  # m of commanded travel: about 4 N on the sphere


def test_rest_frame_shows_the_dot_grid_and_reads_zero(press):
    reading = press.frames(3)
    n_dots = len(press.sensor.dots_rest_px)
    assert n_dots >= 190
    assert reading.n_markers >= 0.95 * n_dots
    assert reading.has_reference
    assert np.array_equal(reading.wrench, np.zeros(4))
    # the detections sit on the simulator's own dots
    d = np.linalg.norm(reading.markers[:, None] - press.sensor.dots_rest_px[None], axis=2)
    assert np.median(d.min(axis=1)) < 0.5
    gt = press.sensor.ground_truth()
    assert gt["normal_force"] == 0.0 and not gt["footprint"].any()


def test_pressing_harder_raises_fz_monotonically(press):
    fz, fn, ke = [], [], []
    for depth in (0.004, 0.006, 0.008, 0.010, 0.012):
        reading = press.press(depth)
        fz.append(reading.wrench[2])
        fn.append(press.sensor.ground_truth()["normal_force"])
        ke.append(press.bench.k_e_tool()[2])
    assert np.all(np.diff(fz) > 0), fz
    assert np.all(np.diff(fn) > 0), fn
    # at rest the solver's normal force is the impedance controller's K e
    assert fn[-1] == pytest.approx(ke[-1], rel=0.05)


@pytest.mark.parametrize(("axis", "sign"), [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)])
def test_stuck_shear_moves_only_its_own_component(press, axis, sign):
    base = press.press(PRESS).wrench.copy()
    offset = press.bench.offset.copy()
    offset[axis] += sign * 0.003
    reading = press.go(offset, steps=3)
    delta = reading.wrench - base
    other = 1 - axis
    assert not press.sensor.ground_truth()["slipping"]
    assert np.sign(delta[axis]) == -sign  # the pad is dragged against the tool's motion
    assert abs(delta[axis]) > 2.0  # px: several pixels of mean dot motion
    assert abs(delta[other]) < 0.2 * abs(delta[axis])
    force = press.sensor.ground_truth()["shear_force"][axis]
    assert np.sign(force) == -sign


def test_twist_gives_tau_z_of_the_documented_sign(press):
    base = press.press(PRESS).wrench.copy()
    offset = press.bench.offset.copy()
    offset[5] = np.radians(6)
    reading = press.go(offset, steps=6)
    gt = press.sensor.ground_truth()
    assert gt["torque_z"] < 0  # the object resists the tool's +z twist
    assert reading.wrench[3] - base[3] < -0.5
    assert abs(reading.wrench[0] - base[0]) < abs(reading.wrench[3] - base[3])


def test_slip_caps_shear_at_mu_fn(press):
    press.press(0.005)
    offset = press.bench.offset.copy()
    seen = []
    for dx in (0.002, 0.004, 0.008, 0.012):
        offset[0] = dx
        reading = press.go(offset, steps=2, rest=0)  # read while dragging
        gt = press.sensor.ground_truth()
        seen.append((reading.wrench[0], gt["slipping"], np.linalg.norm(gt["shear_used"])))
        cap = gt["friction"] * gt["normal_force"]
        assert np.linalg.norm(gt["shear_used"]) <= cap * (1 + 1e-9)
    assert seen[-1][1], "a 12 mm drag on a light press must slip"
    # once slipping, dragging further does not bend the dots further
    assert abs(seen[-1][0]) <= abs(seen[-2][0]) * 1.15 + 0.3
    assert seen[-1][2] == pytest.approx(seen[-2][2], rel=0.15)
