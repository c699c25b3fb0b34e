"""StsProcessor on synthetic tactile frames with known dot displacement fields."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from backend.sts.config import StsConfig
from backend.sts.errors import FrameFormatError, TooFewMarkersError
from backend.sts.processor import StsProcessor
from tests.fakes.sts_images import indent, shear, twist


def settle(proc, frame, n=5):
    """Process the same frame ``n`` times (the low-pass converges) and return the last reading."""
    for _ in range(n):
        reading = proc.process(frame)
    return reading


def press(sensor, depth, radius=50.0):
    return indent(sensor.grid(), sensor.centre, radius, depth, sensor.principal)


def test_at_rest_dots_are_found_and_the_wrench_is_exactly_zero(sensor):
    grid = sensor.grid()
    proc = StsProcessor(reference=sensor.tactile())
    for _ in range(5):
        reading = proc.process(sensor.tactile())  # fresh noise each frame
        dist, _ = cKDTree(reading.markers).query(grid)
        assert np.mean(dist < 1.0) >= 0.95
        assert np.array_equal(reading.wrench, np.zeros(4))
        assert not reading.contact
        assert reading.n_tracked >= 0.95 * len(grid)


def test_stronger_indentation_raises_fz_monotonically_and_turns_contact_on(sensor):
    proc = StsProcessor(reference=sensor.tactile())
    fz, contact = [], []
    for depth in np.arange(0.03, 0.40, 0.03):
        reading = settle(proc, sensor.tactile(press(sensor, depth)), n=3)
        fz.append(reading.wrench[2])
        contact.append(reading.contact)
        # a centred press pushes no way sideways
        assert abs(reading.wrench[0]) < 0.05 and abs(reading.wrench[1]) < 0.05
    fz = np.array(fz)
    assert fz[0] == 0.0  # a light touch stays in the dead-band
    pressed = fz[fz > 0]
    assert len(pressed) >= 6
    assert np.all(np.diff(pressed) > 0)
    assert not contact[0] and contact[-1]
    # release: the flag goes off again after the off-hysteresis
    rest = [proc.process(sensor.tactile()) for _ in range(5)]
    assert not rest[-1].contact and np.array_equal(rest[-1].wrench, np.zeros(4))


def test_a_light_touch_under_a_small_patch_turns_contact_on_in_its_second_frame(sensor):
    """The mean over the membrane stays in the dead-band at a light, small touch (F~ is
    zero); the patch of dots under it moves together, and the flag says so in the
    second frame, where the mean-displacement flag alone never does."""
    touch = sensor.tactile(
        indent(sensor.grid(), np.add(sensor.centre, (30.0, 10.0)), 20.0, 0.2, sensor.principal)
    )
    both = StsProcessor(reference=sensor.tactile())
    mean_only = StsProcessor(StsConfig(contact_patch_on_px=None), reference=sensor.tactile())
    seen = [both.process(touch) for _ in range(6)]
    assert all(np.array_equal(r.wrench, np.zeros(4)) for r in seen)
    assert [r.contact for r in seen] == [False] + [True] * 5
    assert not any(mean_only.process(touch).contact for _ in range(6))
    # lifted: off after the off-hysteresis (contact_frames quiet frames)
    after = [both.process(sensor.tactile()).contact for _ in range(5)]
    assert after == [True, True, True, False, False]


def test_no_contact_at_rest_on_a_noisier_real_like_recording(real_sensor):
    from backend.sts.config import PRESETS

    proc = StsProcessor(PRESETS["real"], reference=real_sensor.tactile())
    readings = [proc.process(real_sensor.tactile()) for _ in range(40)]
    assert not any(r.contact for r in readings)
    assert max(r.patch_px for r in readings) < 0.5 * PRESETS["real"].contact_patch_off_px


@pytest.mark.parametrize(("dx", "dy"), [(3.0, 0.0), (-3.0, 0.0), (0.0, 3.0), (0.0, -3.0)])
def test_shear_moves_its_own_axis_with_the_right_sign(sensor, dx, dy):
    proc = StsProcessor(reference=sensor.tactile())
    grid = sensor.grid()
    for step in (1 / 3, 2 / 3, 1.0):  # ramp, as a tracked stroke would
        pts = shear(grid, sensor.centre, 25.0, dx * step, dy * step)
        reading = settle(proc, sensor.tactile(pts), n=3)
    fx, fy = reading.wrench[:2]
    along, across = (fx, fy) if dx else (fy, fx)
    applied = dx or dy
    assert np.sign(along) == np.sign(applied) and abs(along) > 0.2
    assert abs(across) < 0.1 * abs(along)
    # expected magnitude: the applied mean displacement over all dots
    true_mean = (pts - grid).mean(axis=0)[0 if dx else 1]
    assert along == pytest.approx(true_mean, rel=0.25)


@pytest.mark.parametrize("angle_deg", [6.0, -6.0])
def test_twist_gives_tau_z_of_the_documented_sign(sensor, angle_deg):
    """Rotation from +x toward +y (clockwise on screen, y down) is positive tau_z."""
    proc = StsProcessor(reference=sensor.tactile())
    centre = np.array(sensor.centre)
    for step in np.linspace(0.25, 1.0, 4):
        base = press(sensor, 0.2 * step, radius=45.0)  # a press defines the contact centre
        pts = twist(base, centre, 30.0, np.radians(angle_deg * step))
        reading = settle(proc, sensor.tactile(pts), n=3)
    assert np.sign(reading.wrench[3]) == np.sign(angle_deg)
    assert abs(reading.wrench[3]) > 5 * max(abs(reading.wrench[0]), abs(reading.wrench[1]))
    assert np.linalg.norm(reading.contact_centre - centre) < 6.0


def test_re_references_cleanly_after_a_visual_to_tactile_switch(sensor):
    proc = StsProcessor(reference=sensor.tactile())
    for depth in (0.1, 0.2, 0.3):
        reading = settle(proc, sensor.tactile(press(sensor, depth)), n=2)
    assert reading.wrench[2] > 0
    # visual mode, then back: the rig resets; the first frame is still visual (LED link lag)
    proc.reset()
    first = proc.process(sensor.visual())
    assert not first.has_reference and np.array_equal(first.wrench, np.zeros(4))
    # the membrane came back resting slightly differently: the new rest is the new reference
    new_rest = sensor.grid() + np.array([1.5, -1.0])
    second = proc.process(sensor.tactile(new_rest))
    assert second.new_reference and second.has_reference
    assert np.array_equal(second.wrench, np.zeros(4))
    ref = proc.reference_markers
    assert np.median(cKDTree(new_rest).query(ref)[0]) < 0.5
    later = settle(proc, sensor.tactile(new_rest), n=3)
    assert np.array_equal(later.wrench, np.zeros(4)) and not later.contact
    for dx in (1.0, 2.0, 3.0):
        pushed = settle(proc, sensor.tactile(shear(new_rest, sensor.centre, 25.0, dx, 0.0)), n=2)
    assert pushed.wrench[0] > 0.2  # measured against the new reference


def test_a_stored_reference_replaces_the_first_frame(sensor):
    proc = StsProcessor(reference=sensor.tactile())
    stored = proc.reference_markers
    again = StsProcessor()
    again.reset(stored)
    assert not again.waiting_for_reference
    frame = sensor.tactile(press(sensor, 0.3))
    a, b = proc.process(frame), again.process(frame)
    assert np.allclose(a.wrench, b.wrench)


def test_reference_with_too_few_markers_says_found_and_needed(sensor):
    proc = StsProcessor()
    blank = np.full((120, 212, 3), 90, dtype=np.uint8)
    with pytest.raises(TooFewMarkersError, match=r"has 0 markers but at least 50") as info:
        proc.set_reference(blank)
    assert (info.value.found, info.value.needed) == (0, 50)
    with pytest.raises(TooFewMarkersError, match="visual"):
        proc.set_reference(sensor.visual())
    assert proc.waiting_for_reference


def test_a_frame_of_the_wrong_size_is_refused_or_resized_only_on_request(sensor, real_sensor):
    proc = StsProcessor(reference=sensor.tactile())
    small = real_sensor.tactile()  # 160 x 120
    with pytest.raises(FrameFormatError, match=r"160x120.*expects 212x120"):
        proc.process(small)
    with pytest.raises(FrameFormatError, match="uint8"):
        proc.process(sensor.tactile().astype(np.float32))
    with pytest.raises(FrameFormatError, match="shape"):
        proc.process(sensor.tactile()[:, :, 0])
    resized = StsProcessor(StsConfig(resize=True))
    reading = resized.process(small)
    assert reading.has_reference or reading.n_markers > 0


def test_real_like_warped_recording_finds_markers_and_signals_a_press(real_sensor):
    s = real_sensor
    cfg = StsConfig(
        name="real",
        image_width=160,
        image_height=120,
        homography=s.rectified_from_raw,
        min_area_px=4,
    )
    proc = StsProcessor(cfg)
    ref = proc.set_reference(s.tactile())
    grid = s.grid()
    dist, _ = cKDTree(ref).query(grid)
    assert np.mean(dist < 1.0) >= 0.95  # positions are recovered in rectified px
    depths = [*np.arange(0.03, 0.36, 0.03), 0.36, 0.36, 0.36]  # a press, held
    readings = [proc.process(s.tactile(press(s, d, radius=40.0))) for d in depths]
    assert not readings[0].contact
    assert readings[-1].contact and readings[-1].wrench[2] > 0
    assert readings[-1].n_markers >= 0.8 * len(grid)
    # without the homography the same frames give markers in the wrong (raw) places
    raw = StsProcessor(cfg.replace(homography=None)).set_reference(s.tactile())
    assert np.mean(cKDTree(raw).query(grid)[0] < 1.0) < 0.5


def test_an_off_centre_press_reads_less_as_shear_with_the_perspective_correction(sensor):
    """A press 50 px right of the camera's axis moves its dots outward in the image (the
    pinhole magnifies the patch about the principal point): that is depth, not shear.
    The correction takes out the magnification the spacing depth measures; that depth
    reads low at the patch's rim (its spacing is squeezed by the depth's gradient), so
    it takes out part of it on this steep synthetic press (on the twin's presses, which
    the membrane smooths, the shear readings follow the true shear: bench deformation)."""
    grid = sensor.grid()
    off = (sensor.principal[0] + 50.0, sensor.principal[1] + 15.0)
    outward = (indent(grid, off, 45.0, 0.1, sensor.principal) - grid).mean(axis=0)
    readings = {}
    for correct in (True, False):
        proc = StsProcessor(StsConfig(perspective_correction=correct), reference=sensor.tactile())
        for step in np.linspace(0.1, 1.0, 10):
            frame = sensor.tactile(indent(grid, off, 45.0, 0.1 * step, sensor.principal))
            reading = settle(proc, frame, n=3)
        readings[correct] = reading.wrench
    assert readings[True][2] == pytest.approx(readings[False][2], rel=0.1)  # the same depth
    assert readings[False][0] == pytest.approx(outward[0], rel=0.2)  # read as a pull to +x
    assert 0 < readings[True][0] < 0.8 * readings[False][0]
    assert 0 < readings[True][1] < 0.9 * readings[False][1]
    # a shear on top still reads as itself
    proc = StsProcessor(reference=sensor.tactile())
    for step in np.linspace(0.1, 1.0, 10):
        pressed = indent(grid, off, 45.0, 0.1 * step, sensor.principal)
        corrected = settle(proc, sensor.tactile(shear(pressed, off, 25.0, 0.0, 3.0 * step)), n=3)
    applied = (shear(grid, off, 25.0, 0.0, 3.0) - grid).mean(axis=0)[1]
    assert corrected.wrench[1] - readings[True][1] == pytest.approx(applied, rel=0.25)
