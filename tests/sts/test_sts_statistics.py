"""Deformation statistics (pitch, displacement in px and pitches, unmatched share) on
synthetic frames with a known displacement field, and the analyze CLI's preset choice."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from backend.sts.processor import StsProcessor
from studio.cli import main
from tests.fakes.sts_images import shear


def sheared_frames(sensor, dx, dy, ramp=4, hold=12):
    """Rest, a shear ramping to (dx, dy) px over ``ramp`` frames, held ``hold`` frames
    (the low-pass settles); returns the frames and the final true dot positions."""
    grid = sensor.grid()
    centre, radius = sensor.centre, 35.0
    frames = [sensor.tactile()]
    for k in range(1, ramp + 1):
        frames.append(sensor.tactile(shear(grid, centre, radius, dx * k / ramp, dy * k / ramp)))
    final = shear(grid, centre, radius, dx, dy)
    frames += [sensor.tactile(final) for _ in range(hold)]
    return frames, grid, final


def test_statistics_match_the_applied_displacement_field(sensor):
    frames, grid, final = sheared_frames(sensor, 3.0, -1.5)
    proc = StsProcessor()
    readings = [proc.process(f) for f in frames]
    last = readings[-1]
    assert last.contact
    stats = last.deformation
    assert stats.pitch_px == pytest.approx(sensor.pitch, rel=0.03)
    truth = np.linalg.norm(final - grid, axis=1)
    assert stats.disp_median_px == pytest.approx(np.median(truth), abs=0.3)
    assert stats.disp_p95_px == pytest.approx(np.percentile(truth, 95), abs=0.3)
    assert stats.disp_max_px == pytest.approx(truth.max(), abs=0.5)
    assert stats.disp_p95_pitch == pytest.approx(stats.disp_p95_px / stats.pitch_px)
    assert stats.unmatched == 0.0
    # no reference yet (a visual frame first): no statistics rather than made-up ones
    assert StsProcessor().process(sensor.visual()).deformation is None


def test_unmatched_share_counts_the_dots_that_vanished(sensor):
    frames, grid, final = sheared_frames(sensor, 2.0, 0.0, hold=4)
    proc = StsProcessor()
    for f in frames:
        proc.process(f)
    keep = np.ones(len(grid), bool)
    keep[::5] = False  # every fifth dot hidden, e.g. under a dark object
    reading = proc.process(sensor.tactile(final[keep]))
    assert reading.deformation.unmatched == pytest.approx(0.2, abs=0.02)


def write(frames, folder):
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"f{i:03d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    return folder


def last_json(capsys):
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_analyze_summarises_contact_frames_in_pitches(sensor, tmp_path, capsys):
    frames, grid, final = sheared_frames(sensor, 3.0, 0.0)
    assert main(["sts", "analyze", str(write(frames, tmp_path / "rec")), "--json"]) == 0
    result = last_json(capsys)
    d = result["summary"]["deformation"]
    contact = [r for r in result["frames"] if r["contact"]]
    assert d["contact_frames"] == len(contact) > 0
    assert d["pitch_px"] == pytest.approx(sensor.pitch, rel=0.03)
    truth = np.percentile(np.linalg.norm(final - grid, axis=1), 95) / sensor.pitch
    assert d["disp_p95_pitch"]["max"] == pytest.approx(truth, abs=0.05)
    assert set(result["frames"][-1]["deformation"]) >= {"disp_p95_px", "unmatched"}


def test_analyze_picks_the_preset_by_frame_size(sensor, real_sensor, tmp_path, capsys):
    real = write([real_sensor.tactile()] * 2, tmp_path / "real")
    assert main(["sts", "analyze", str(real), "--json"]) == 0
    assert last_json(capsys)["summary"]["config"]["name"] == "real"
    sim = write([sensor.tactile()] * 2, tmp_path / "sim")
    assert main(["sts", "analyze", str(sim), "--json"]) == 0
    assert last_json(capsys)["summary"]["config"]["name"] == "sim"
    odd = tmp_path / "odd"
    odd.mkdir()
    cv2.imwrite(str(odd / "a.png"), np.zeros((100, 100, 3), np.uint8))
    with pytest.raises(SystemExit) as info:
        main(["sts", "analyze", str(odd)])
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert "100x100" in err and "sim (212x120)" in err and "real (160x120)" in err


def test_a_recorded_stream_is_summarised_as_the_review_tab_shows_it(sensor):
    from backend.sts.stream import recording_deformation
    from studio.ui.review_deformation import describe

    frames, grid, final = sheared_frames(sensor, 3.0, 0.0)
    stream = [("visual", sensor.visual(), None)] + [("tactile", f, None) for f in frames]
    stats = recording_deformation(stream)
    assert stats["tactile_frames"] == len(frames) and stats["reference_markers"] == len(grid)
    truth = np.percentile(np.linalg.norm(final - grid, axis=1), 95) / sensor.pitch
    assert stats["disp_p95_pitch"]["max"] == pytest.approx(truth, abs=0.05)
    assert "contact frames" in describe(stats) and "pitch" in describe(stats)
    idle = recording_deformation([("tactile", sensor.tactile(), None)] * 3)
    assert idle["contact_frames"] == 0 and "no contact frames" in describe(idle)
