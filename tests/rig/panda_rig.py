"""A real-rig description for tests: the panda-python fake, video files as cameras,
the fake serial LED controller. ``write_rig(folder)`` writes it all and returns the path."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from tests.fakes import fake_panda_py, fake_serial
from tests.fakes.sts_images import FakeSts

#: start joints of the test rig's tasks (rad), near the fake arm's home Q0
START_JOINTS = {
    "FlatHandleOpen": [0.05, -0.30, -0.02, -2.20, 0.00, 1.90, 0.80],
    "GlassKnobOpen": [-0.05, -0.32, 0.02, -2.18, 0.00, 1.92, 0.70],
}
TOOL_OFFSET = [0.0, 0.0, 0.2]
LED_PORT = "/dev/ttyFAKE-LED"


def write_video(path: Path, frames: list[np.ndarray], fps: float = 30.0) -> Path:
    """RGB frames (H, W, 3) uint8 -> an MJPG .avi that OpenCV reads back."""
    h, w = frames[0].shape[:2]
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert out.isOpened(), "OpenCV cannot write MJPG video here"
    for f in frames:
        out.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    out.release()
    return path


def _toml_list(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def rig_toml(host: str, *, wrist: str = "wrist.avi", sts: str = "sts.avi", extra: str = "") -> str:
    starts = "\n".join(f"{k} = {_toml_list(v)}" for k, v in START_JOINTS.items())
    return f"""
[robot]
ip = "{host}"
module = "tests.fakes.fake_panda_py"

[tool]
offset_pos = {_toml_list(TOOL_OFFSET)}

[start_joints]
{starts}

[workspace]
lower = [0.25, -0.4, 0.30]
upper = [0.70, 0.4, 0.60]

[cameras.wrist]
source = "{wrist}"
width = 212
height = 120

[cameras.sts]
source = "{sts}"
width = 212
height = 120

[sts]
preset = "sim"

[led]
kind = "serial"
port = "{LED_PORT}"
module = "tests.fakes.fake_serial"
query = "?\\n"
reply = "STS-LED"
{extra}
"""


def write_rig(folder: Path, host: str = "172.16.0.2", *, extra: str = "") -> Path:
    """Videos (a moving grey wrist view, STS tactile frames), the LED port, the rig file;
    a fresh fake arm at ``host``."""
    folder.mkdir(parents=True, exist_ok=True)
    wrist = [np.full((120, 212, 3), 60 + 10 * i, np.uint8) for i in range(8)]
    sts = FakeSts(seed=1).tactile()
    write_video(folder / "wrist.avi", wrist)
    write_video(folder / "sts.avi", [sts] * 4)
    fake_serial.PORTS[LED_PORT] = fake_serial.FakeLedController()
    fake_panda_py.ARMS.pop(host, None)
    path = folder / "rig.toml"
    path.write_text(rig_toml(host, extra=extra))
    return path
