"""The rig description file and ``sts-studio rig check``: the example in docs/ is valid,
a bad file names the field and what would be valid (exit 2), and the check connects to
the robot, each camera and the LED switch and reports them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from backend.rig.errors import RigFileError
from backend.rig.rigfile import DESIGN_STIFFNESS, load_rigfile
from sim.tasks import TASKS
from studio.cli import main
from tests.fakes import fake_panda_py, fake_serial
from tests.rig.panda_rig import LED_PORT, rig_toml, write_rig

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "rig.example.toml"
HOST = "172.16.0.11"


def test_the_example_rig_file_is_valid_and_describes_a_whole_rig() -> None:
    rig = load_rigfile(EXAMPLE)
    assert rig.robot.ip and rig.robot.module == "panda_py"
    assert rig.robot.stiffness == DESIGN_STIFFNESS
    assert set(rig.start_joints) == {*TASKS, "calibration"}  # every task, and calibration
    assert set(rig.cameras) == {"wrist", "sts"}
    assert rig.cameras["sts"].size == rig.sts.size and rig.sts.homography is not None
    assert rig.led.kind == "serial" and rig.led.port
    limits = rig.safety_limits()
    assert limits.box_lower == rig.box_lower and limits.box_upper == rig.box_upper


BAD = [
    ('[robot]\nmodule = "panda_py"\n', "robot.ip: is required"),
    ('[robot]\nip = "x"\nspeed = 1\n', "robot: unknown key speed; valid: ip, module, stiffness"),
    ('[robot]\nip = "x"\nstiffness = [750, 750]\n', "robot.stiffness: must be a list of 6 numbers"),
    (
        '[robot]\nip = "x"\nspeed_factor = 3\n',
        "robot.speed_factor: 3 is out of range; valid: 0.01..1.0",
    ),
    (
        '[robot]\nip = "x"\n[led]\nkind = "usb"\n',
        "led.kind: 'usb' is not valid; valid: manual, serial",
    ),
    ('[robot]\nip = "x"\n[led]\nkind = "serial"\n', "led.port: is required for kind = 'serial'"),
    (
        '[robot]\nip = "x"\n[sts]\npreset = "lab"\n',
        "sts.preset: 'lab' is not valid; valid: sim, real",
    ),
    (
        '[robot]\nip = "x"\n[sts]\nthreshold_block = 4\n',
        "sts: threshold_block must be an odd number",
    ),
    (
        '[robot]\nip = "x"\n[start_joints]\nDoorOpen = [0, 0, 0, -1, 0, 1, 0]\n',
        "start_joints: unknown key DoorOpen; valid: FlatHandleOpen, FlatHandleClose",
    ),
    (
        '[robot]\nip = "x"\n[start_joints]\nGlassKnobOpen = [0, 0, 0, 0, 0, 1, 0]\n',
        "start_joints.GlassKnobOpen[3]: 0.0 rad is outside joint 4's limits",
    ),
    ('[robot]\nip = "x"\n[workspace]\nlower = [0.5, 0, 0]\nupper = [0.4, 1, 1]\n', "not on x"),
    ('[robot]\nip = "x"\n[cameras.wrist]\nwidth = 212\n', "cameras.wrist.source: is required"),
    ('[robot]\nip = "x"\n[cameras.wrist]\nsource = "gone.mp4"\n', "gone.mp4' does not exist"),
    (
        '[robot]\nip = "x"\n[cameras.side]\nsource = 0\n',
        "cameras: unknown key side; valid: wrist, sts",
    ),
    (
        '[robot]\nip = "x"\n[cameras.sts]\nsource = 2\nwidth = 212\n',
        "cameras.sts: frames of 212x120 px do not match the STS config's 160x120 px",
    ),
    (
        '[robot]\nip = "x"\n[tool]\noffset_quat = [1, 1, 0, 0]\n',
        "tool.offset_quat: must have unit norm",
    ),
    ('[robots]\nip = "x"\n', "rig file: unknown key robots; valid: robot, tool, start_joints"),
    ("[robot\n", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m for _, m in BAD])
def test_a_bad_rig_file_names_the_field_and_what_is_valid(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "rig.toml"
    path.write_text(text)
    with pytest.raises(RigFileError) as err:
        load_rigfile(path)
    assert message in str(err.value)


def test_rig_check_reports_the_robot_each_camera_and_the_led(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_rig(tmp_path, HOST)
    assert main(["rig", "check", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"ok    robot         {HOST} reachable: mode kIdle, errors none" in out
    assert "joints [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785] rad" in out
    for cam in ("wrist", "sts"):
        assert f"ok    camera {cam}" in out and f"{cam}.avi: 212x120 px, 30.0 fps nominal" in out
    assert "ok    led" in out and "STS-LED mode=" in out
    assert fake_panda_py.ARMS[HOST].controller is None  # the check commanded nothing
    # as JSON, one row per part
    assert main(["rig", "check", str(path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["part"] for r in rows] == ["robot", "camera wrist", "camera sts", "led"]
    assert rows[1]["data"]["size"] == [212, 120] and rows[1]["data"]["nominal_fps"] == 30.0


def test_rig_check_fails_on_each_part_that_does_not_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_rig(tmp_path, HOST)
    fake_panda_py.arm(HOST).unplug()
    fake_serial.PORTS[LED_PORT].answers = False
    (tmp_path / "sts.avi").write_bytes(b"not a video")
    assert main(["rig", "check", str(path)]) == 1
    out = capsys.readouterr().out
    assert f"FAIL  robot         {HOST} is not reachable" in out
    assert "ok    camera wrist" in out
    assert "FAIL  camera sts" in out and "could not be opened" in out
    assert "FAIL  led" in out and "did not answer '?\\n'" in out


def test_rig_check_on_a_bad_file_names_the_field_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    write_rig(tmp_path, HOST)
    path = tmp_path / "bad.toml"
    path.write_text(rig_toml(HOST).replace('kind = "serial"', 'kind = "bluetooth"'))
    assert main(["rig", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml: led.kind: 'bluetooth' is not valid; valid: manual, serial" in err


def test_the_readme_commands_for_a_real_panda_parse_with_the_example_file() -> None:
    import argparse
    import re

    from studio.cli import _resolve, all_commands
    from studio.cli_options import add_config_arguments, config_from_namespace

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## On a real Panda") :]
    section = section[: section.index("\n## ", 3)]
    assert "docs/rig.example.toml" in section
    lines = re.findall(r"`\.venv/bin/sts-studio ([^`]+)`", section)
    assert any(line.startswith("rig check rig.toml") for line in lines)
    assert any(line.startswith("serve --robot panda --rig rig.toml") for line in lines)
    by_words = {c.name: c for c in all_commands()}
    for line in lines:
        words = line.replace("rig.toml", str(EXAMPLE)).split()
        n = 2 if " ".join(words[:2]) in by_words else 1
        command = by_words[" ".join(words[:n])]
        parser = argparse.ArgumentParser()
        add_config_arguments(parser, _resolve(command.config))
        config = config_from_namespace(_resolve(command.config), parser.parse_args(words[n:]))
        if command.name == "serve":  # validated the example rig file for the Panda
            assert config.robot == "panda" and config.rig_file.robot.ip


def test_a_video_file_camera_is_resized_and_loops(tmp_path: Path) -> None:
    import numpy as np

    from backend.rig.cameras import Camera
    from backend.rig.rigfile import CameraSpec
    from tests.rig.panda_rig import write_video

    frames = [np.full((120, 212, 3), v, np.uint8) for v in (40, 120, 200)]
    video = write_video(tmp_path / "clip.avi", frames)
    cam = Camera(CameraSpec("wrist", video, width=106, height=60)).open()
    try:
        got = [cam.read() for _ in range(7)]
    finally:
        cam.close()
    assert all(f is not None and f.shape == (60, 106, 3) for f in got)
    levels = [int(np.median(f)) for f in got if f is not None]
    assert np.allclose(levels, [40, 120, 200, 40, 120, 200, 40], atol=8)  # from the start again
