"""Calibration on the twin and the fit's refusals, on synthetic data."""

from __future__ import annotations

import numpy as np
import pytest

from backend import store as st
from backend.workflows.calibration_fit import (
    AxisFit,
    Calibration,
    CalibrationRefused,
    fit_calibration,
    fit_linear,
    fit_piecewise,
)
from backend.workflows.calibration_run import store_calibration
from backend.workflows.force_matching import matched_poses, matching_offsets


def test_calibration_on_the_twin_fits_the_normal_axis(calibration_run, store):
    cal = calibration_run.calibration
    z = cal.fits["z"]
    assert z.kind == "piecewise" and z.r2 >= 0.95
    assert z.slope > 0 and z.slope2 > 0 and 0.002 <= z.knee <= 0.009
    assert z.e_max > 0.015  # presses went well into the gel
    assert cal.matched_axes == ("z",)
    for axis in ("x", "y"):  # stuck shear reads linearly too
        assert cal.fits[axis].r2 > 0.9
    assert set(calibration_run.plots) == {"x", "y", "z", "tz"}
    assert all(png.startswith(b"\x89PNG") for png in calibration_run.plots.values())
    cal_id = store_calibration(store, calibration_run, accept=True)
    active = st.active_calibration(store)
    assert active.id == cal_id and Calibration.from_dict(active.params).fits["z"] == z
    assert st.get_calibration_plot(store, calibration_id=cal_id, name="z")[:4] == b"\x89PNG"


def _press_data(n=40, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    e = np.linspace(0, 0.025, n)
    f = np.where(e < 0.005, 4.0 * e, 0.02 + 2.0 * (e - 0.005)) + noise * rng.standard_normal(n)
    return e, f


def test_piecewise_fit_finds_the_knee():
    e, f = _press_data(noise=1e-4)
    fit = fit_piecewise("z", e, f)
    assert fit.r2 > 0.99 and abs(fit.knee - 0.005) < 0.001
    assert abs(fit.slope - 4.0) < 0.3 and abs(fit.slope2 - 2.0) < 0.1


def test_a_reading_blind_to_the_first_millimetres_is_fitted_not_refused():
    # the processor's dead-band reads a straight press with little dot motion as 0
    e = np.linspace(0, 0.016, 26)
    f = np.where(e < 0.004, 0.0, 2.5 * (e - 0.004))
    fit = fit_piecewise("z", e, f)
    assert fit.r2 > 0.98 and fit.slope < 0.5 < fit.slope2
    e_test = np.linspace(0.006, 0.015, 10)
    np.testing.assert_allclose(fit.invert(fit.predict(e_test)), e_test, atol=1e-6)
    # a reading flat over the whole range is still refused
    with pytest.raises(CalibrationRefused, match=r"flat|monotonic"):
        fit_piecewise("z", e, 0.5 + 1e-3 * e)
    with pytest.raises(CalibrationRefused, match="flat"):  # rises, then saturates
        fit_piecewise("z", e, np.minimum(e, 0.004) * 5.0 + 1e-4 * e)


def test_a_press_that_bottoms_the_gel_out_ends_the_calibrated_range_where_it_saturates():
    # two segments up to 16 mm, then the reading stays put: the gel bottomed out
    rng = np.random.default_rng(3)
    e = np.linspace(0.0005, 0.024, 48)
    rising = np.where(e < 0.005, 4.0 * e, 0.02 + 2.0 * (e - 0.005))
    f = np.minimum(rising, 0.02 + 2.0 * 0.011) + 2e-4 * rng.standard_normal(e.size)
    fit = fit_piecewise("z", e, f)
    beyond = int(np.sum(e > 0.016))
    assert abs(fit.n_saturated - beyond) <= 1 and fit.e_data_max == pytest.approx(e.max())
    assert 0.015 <= fit.e_max <= 0.017  # the calibrated range ends where it saturated
    assert abs(fit.knee - 0.005) < 0.001 and abs(fit.slope2 - 2.0) < 0.15
    assert fit.r2 > 0.99  # over every sample, the flat tail included
    two = fit_piecewise("z", e[e <= 0.016], f[e <= 0.016])
    assert two.n_saturated == 0 and two.e_data_max is None  # nothing to cut
    # a reading beyond the saturation inverts to the end of the range, not past it
    assert float(fit.invert(f.max())) == pytest.approx(fit.e_max)
    np.testing.assert_allclose(fit.predict([0.02, 0.024]), fit.predict(fit.e_max))
    # a stored calibration without the new fields still reads
    old = {k: v for k, v in fit.__dict__.items() if k not in ("n_saturated", "e_data_max")}
    assert AxisFit(**old).n_saturated == 0


def test_too_few_points_are_refused():
    e, f = _press_data(n=6)
    with pytest.raises(CalibrationRefused, match="only 6 samples"):
        fit_piecewise("z", e, f)


def test_no_contact_is_refused():
    e, _ = _press_data()
    with pytest.raises(CalibrationRefused, match="no signal"):
        fit_linear("x", e, np.zeros_like(e))


def test_flat_slope_is_refused():
    rng = np.random.default_rng(1)
    e = np.linspace(-0.01, 0.01, 40)
    with pytest.raises(CalibrationRefused, match="flat"):
        fit_linear("x", e, 0.5 + 0.01 * rng.standard_normal(40))


def test_non_monotonic_normal_reading_is_refused():
    e = np.linspace(0, 0.025, 40)
    f = 0.05 - 2.0 * e  # reading falls as the press deepens
    with pytest.raises(CalibrationRefused, match="monotonic"):
        fit_piecewise("z", e, f)


def test_force_matching_axis_must_be_calibrated():
    e, f = _press_data()
    with pytest.raises(CalibrationRefused, match="were not calibrated"):
        fit_calibration({"z": (e, f)}, matched_axes=("z", "x"))


def test_inversion_round_trips_on_synthetic_data():
    e, f = _press_data()
    cal = fit_calibration(
        {"z": (e, f), "x": (np.linspace(-0.01, 0.01, 20), -3.0 * np.linspace(-0.01, 0.01, 20))}
    )
    z = cal.fits["z"]
    e_test = np.linspace(0.0005, 0.024, 25)
    np.testing.assert_allclose(z.invert(z.predict(e_test)), e_test, atol=1e-9)
    # offsets clip to the calibrated range
    assert z.invert(np.array([10.0]))[0] == pytest.approx(z.e_max)
    # poses shift along the tool z by the inverted error; x is not matched by default
    wrench = np.zeros((7, 4))
    wrench[:, 2] = z.predict(0.012)
    wrench[:, 0] = 0.03
    offsets = matching_offsets(cal, wrench)
    np.testing.assert_allclose(offsets[:, 2], 0.012, atol=1e-9)
    np.testing.assert_allclose(offsets[:, [0, 1, 3, 4, 5]], 0.0)
    poses = np.tile([0.5, 0.0, 0.5, np.cos(0.4), 0.0, np.sin(0.4), 0.0], (7, 1))
    shifted = matched_poses(cal.with_axes(["z", "x"]), poses, wrench)
    rot_z = np.array([np.sin(0.8), 0.0, np.cos(0.8)])  # the tool z of that quaternion, world
    np.testing.assert_allclose((shifted[:, :3] - poses[:, :3]) @ rot_z, 0.012, atol=1e-6)


def test_median_filter_removes_single_step_spikes():
    fit = AxisFit("z", "linear", 2.0, e_min=0.0, e_max=0.02)
    cal = Calibration({"z": fit})
    wrench = np.zeros((9, 4))
    wrench[:, 2] = 0.02
    wrench[4, 2] = 0.5  # one bad frame
    np.testing.assert_allclose(matching_offsets(cal, wrench)[:, 2], 0.01)
