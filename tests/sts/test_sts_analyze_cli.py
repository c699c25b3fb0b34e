"""``sts-studio sts analyze`` on recordings written to disk, and its errors."""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from backend.sts.config import PRESETS
from backend.sts.processor import StsProcessor
from studio.cli import main
from tests.fakes.sts_images import indent


def press_sequence(sensor, n=10):
    """RGB frames: rest, then a press growing to depth 0.36 (contact on near the end)."""
    grid = sensor.grid()
    frames = [sensor.tactile()]
    for k in range(1, n):
        depth = 0.36 * k / (n - 1)
        frames.append(sensor.tactile(indent(grid, sensor.centre, 50.0, depth, sensor.principal)))
    return frames + [frames[-1]] * 3


def write_folder(frames, folder):
    folder.mkdir()
    for i, frame in enumerate(frames):
        cv2.imwrite(str(folder / f"frame_{i:04d}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    return folder


def in_process(frames_bgr):
    proc = StsProcessor()
    return [proc.process(f).wrench.tolist() for f in frames_bgr]


def run_cli(capsys, *argv):
    code = main(["sts", "analyze", *argv])
    return code, capsys.readouterr()


def test_png_folder_gives_the_same_wrench_as_in_process(sensor, tmp_path, capsys):
    frames = press_sequence(sensor)
    folder = write_folder(frames, tmp_path / "rec")
    code, out = run_cli(capsys, str(folder), "--json")
    assert code == 0
    result = json.loads(out.out.strip().splitlines()[-1])
    expected = in_process([cv2.cvtColor(f, cv2.COLOR_RGB2BGR) for f in frames])
    got = [row["wrench"] for row in result["frames"]]
    assert np.allclose(got, expected, atol=1e-12)
    summary = result["summary"]
    assert summary["frames"] == len(frames) and summary["reference_markers"] == 200
    assert summary["markers"]["max"] == 200
    assert 0 < summary["contact_fraction"] < 1
    assert summary["max_abs_wrench"][2] == pytest.approx(max(w[2] for w in expected))
    assert set(result["frames"][0]) >= {"markers", "tracked", "wrench", "contact"}


def test_video_file_through_the_console_script_matches_in_process(sensor, tmp_path):
    frames = press_sequence(sensor, n=6)
    video = tmp_path / "press.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"FFV1"), 10, (212, 120))
    assert writer.isOpened()
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    proc = subprocess.run(
        [sys.executable, "-m", "studio.cli", "sts", "analyze", str(video), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    cap = cv2.VideoCapture(str(video))
    decoded = []
    while (ok_frame := cap.read())[0]:
        decoded.append(ok_frame[1])
    cap.release()
    assert len(decoded) == len(frames) == result["summary"]["frames"]
    got = [row["wrench"] for row in result["frames"]]
    assert np.allclose(got, in_process(decoded), atol=1e-12)
    # FFV1 is lossless: the same as processing the frames before they were written
    assert np.allclose(got, in_process([cv2.cvtColor(f, cv2.COLOR_RGB2BGR) for f in frames]))


def test_readable_table_without_json(sensor, tmp_path, capsys):
    folder = write_folder(press_sequence(sensor, n=4), tmp_path / "rec")
    code, out = run_cli(capsys, str(folder))
    assert code == 0
    assert "Fz" in out.out and "frame_0000.png" in out.out and "reference markers" in out.out


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda tmp, s: tmp / "missing.avi", "does not exist; valid: a video file"),
        (lambda tmp, s: (tmp / "empty").mkdir() or tmp / "empty", "holds no images"),
        (
            lambda tmp, s: (tmp / "junk.avi").write_text("not a video") and tmp / "junk.avi",
            "cannot open",
        ),
    ],
)
def test_unreadable_recordings_exit_2_saying_what_is_valid(tmp_path, capsys, sensor, make, message):
    with pytest.raises(SystemExit) as info:
        run_cli(capsys, str(make(tmp_path, sensor)))
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_bad_reference_and_wrong_frame_size_exit_2(sensor, real_sensor, tmp_path, capsys):
    folder = write_folder(press_sequence(sensor, n=3), tmp_path / "rec")
    visual = tmp_path / "visual.png"
    cv2.imwrite(str(visual), np.full((120, 212, 3), 80, dtype=np.uint8))
    with pytest.raises(SystemExit) as info:
        run_cli(capsys, str(folder), "--reference", str(visual))
    assert info.value.code == 2
    assert "0 markers but at least 50" in capsys.readouterr().err

    with pytest.raises(SystemExit) as info:
        run_cli(capsys, str(folder), "--sensor", "real")
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert "212x120" in err and "expects 160x120" in err and "--resize" in err

    small = write_folder([real_sensor.tactile()] * 2, tmp_path / "small")
    code, _ = run_cli(capsys, str(small), "--resize", "--json")
    assert code == 0  # an explicit opt-in resizes to the sensor's 212x120


def test_homography_file_is_read_and_a_bad_one_refused(real_sensor, tmp_path, capsys):
    s = real_sensor
    folder = write_folder([s.tactile()] * 3, tmp_path / "rec")
    good = tmp_path / "h.json"
    good.write_text(json.dumps({"homography": s.rectified_from_raw.tolist()}))
    code, out = run_cli(
        capsys, str(folder), "--sensor", "real", "--homography", str(good), "--json"
    )
    assert code == 0
    summary = json.loads(out.out.strip().splitlines()[-1])["summary"]
    assert summary["reference_markers"] >= 0.95 * len(s.grid())
    assert np.allclose(summary["config"]["homography"], s.rectified_from_raw)
    bad = tmp_path / "bad.json"
    bad.write_text("[[1, 0], [0, 1]]")
    with pytest.raises(SystemExit) as info:
        run_cli(capsys, str(folder), "--sensor", "real", "--homography", str(bad))
    assert info.value.code == 2 and "3x3" in capsys.readouterr().err


def test_a_stored_config_file_drives_the_analysis(real_sensor, tmp_path, capsys):
    s = real_sensor
    folder = write_folder([s.tactile()] * 2, tmp_path / "rec")
    cfg = PRESETS["real"].replace(homography=s.rectified_from_raw)
    stored = tmp_path / "sensor.json"
    stored.write_text(cfg.to_json())
    code, out = run_cli(capsys, str(folder), "--config", str(stored), "--json")
    assert code == 0
    assert json.loads(out.out.strip().splitlines()[-1])["summary"]["config"] == cfg.to_dict()
    stored.write_text('{"image_width": 160, "pitch": 9}')
    with pytest.raises(SystemExit) as info:
        run_cli(capsys, str(folder), "--config", str(stored))
    assert info.value.code == 2 and "valid keys" in capsys.readouterr().err
