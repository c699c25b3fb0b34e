"""``sts-studio rig check RIG.toml``: validate a rig file, then connect to each part.

Reports one line per part and exits 0 when every part answered, 1 when one did not,
2 when the file itself is invalid (the message names the field and what is valid):

- the robot: reachable at ``robot.ip`` through panda-python, its mode, active errors and
  joints now (handy for filling in ``start_joints``); nothing is commanded;
- each camera: the size it delivers and the size the rig gets, its nominal rate and the
  rate frames were read at;
- the LED switch: opened, and its answer to ``led.query``.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from backend.rig.cameras import Camera
from backend.rig.errors import CameraError, LedError, RigFileError
from backend.rig.led import make_led_switch
from backend.rig.rigfile import RigFile, load_rigfile


@dataclass
class RigCheckConfig:
    rig: Path = field(metadata={"help": "the rig file (TOML)", "positional": True})
    frames: int = field(default=10, metadata={"help": "frames to read from each camera"})
    json: bool = field(default=False, metadata={"help": "print the report as JSON"})


@dataclass(frozen=True)
class PartReport:
    part: str  # "robot", "camera wrist", "camera sts", "led"
    ok: bool
    detail: str
    data: dict[str, Any] = field(default_factory=dict)


def check_robot(rig: RigFile) -> PartReport:
    from backend.rig.errors import RobotError
    from backend.rig.panda import import_driver

    ip = rig.robot.ip
    try:
        mod = import_driver(rig.robot.module)
        panda = mod.Panda(ip)
        state = panda.get_state()
    except RobotError as exc:
        return PartReport("robot", False, str(exc))
    except Exception as exc:  # libfranka's errors reach Python as RuntimeError
        return PartReport("robot", False, f"{ip} is not reachable: {exc}")
    mode = getattr(state.robot_mode, "name", str(state.robot_mode))
    q = [round(float(x), 4) for x in state.q]
    errors = repr(state.current_errors) if state.current_errors else "none"
    detail = f"{ip} reachable: mode {mode}, errors {errors}, joints {q} rad"
    return PartReport("robot", True, detail, {"ip": ip, "mode": mode, "q": q})


def check_camera(rig: RigFile, name: str, frames: int) -> PartReport:
    cam = Camera(rig.cameras[name])
    try:
        info = cam.probe(frames=frames)
    except CameraError as exc:
        return PartReport(f"camera {name}", False, str(exc))
    finally:
        cam.close()
    (nw, nh), (w, h) = info.native_size, info.size
    sized = f"{nw}x{nh} px" + (f" (resized to {w}x{h})" if (nw, nh) != (w, h) else "")
    nominal = f"{info.nominal_fps:.1f} fps nominal" if info.nominal_fps > 0 else "rate unknown"
    detail = f"{info.source}: {sized}, {nominal}, read at {info.measured_fps:.1f} fps"
    return PartReport(f"camera {name}", True, detail, asdict(info))


def check_led(rig: RigFile) -> PartReport:
    switch = make_led_switch(rig.led)
    try:
        switch.open()
        answer = switch.probe()
    except LedError as exc:
        return PartReport("led", False, str(exc))
    finally:
        switch.close()
    return PartReport("led", True, f"{rig.led.kind}: {answer}", {"kind": rig.led.kind})


def check_rig(rig: RigFile, frames: int = 10) -> list[PartReport]:
    reports = [check_robot(rig)]
    reports += [check_camera(rig, name, frames) for name in rig.cameras]
    if not rig.cameras:
        reports.append(PartReport("cameras", False, "no [cameras.wrist] or [cameras.sts] table"))
    reports.append(check_led(rig))
    return reports


def run(config: RigCheckConfig) -> int:
    try:
        rig = load_rigfile(config.rig)
    except RigFileError as exc:
        print(f"sts-studio rig check: {exc}", file=sys.stderr)
        return 2
    reports = check_rig(rig, frames=max(1, config.frames))
    if config.json:
        print(json.dumps([asdict(r) for r in reports], indent=2))
    else:
        print(f"{rig.path}:")
        width = max(len(r.part) for r in reports)
        for r in reports:
            print(f"  {'ok  ' if r.ok else 'FAIL'}  {r.part.ljust(width)}  {r.detail}")
    return 0 if all(r.ok for r in reports) else 1
