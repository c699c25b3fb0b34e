"""The rig description file: what a real robot cell is made of, in one TOML file.

``sts-studio serve --robot panda --rig rig.toml`` and ``sts-studio rig check rig.toml``
read it. Tables (every key is optional unless marked; ``docs/rig.example.toml`` shows
them all)::

    [robot]        ip (required), module, stiffness (6,), damping_ratio, nullspace_stiffness, speed_factor,
                   freedrive_damping (7,)
    [tool]         offset_pos (3,) m and offset_quat (4,) wxyz: the STS membrane
                   (the rig's tool frame, +z out of the membrane) in the flange frame
    [start_joints] TASK = (7,) rad, one row per task (sim.tasks.TASKS) that the robot
                   can reset to, and ``calibration``: the membrane just short of the
                   fixed calibration object (the glass knob)
    [workspace]    lower, upper (3,) m: the workspace box of the tool, robot base frame
    [cameras.wrist], [cameras.sts]
                   source (device index, V4L2 path or video file; required), width,
                   height (px delivered to the rig), loop (video files)
    [sts]          preset (backend.sts.config.PRESETS), homography (3x3), and any other
                   StsConfig field as an override
    [led]          kind ("manual" | "serial"), port, baud, visual, tactile, query,
                   reply, timeout_s, open_delay_s, module

Everything is validated when the file is loaded: an error names the field
(``robot.ip``, ``cameras.sts.width``) and what would be valid, and nothing starts.
Relative video-file paths are relative to the rig file's folder.

Why ``robot.module`` and ``led.module``: they name the Python module that provides
panda-python's (``panda_py``) and pyserial's (``serial``) API. The defaults are the real
packages; a lab with its own build sets it, and the tests point it at fakes under
``tests/fakes`` without the package knowing about them.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from backend.rig.errors import RigFileError
from backend.rig.safety import SafetyLimits
from backend.sts.config import PRESETS, StsConfig
from sim.contract import CAMERAS, IMAGE_HEIGHT, IMAGE_WIDTH
from sim.tasks import TASKS

#: Cartesian stiffness (DESIGN.md section 3): 750 N/m translational, 15 Nm/rad rotational.
DESIGN_STIFFNESS = (750.0, 750.0, 750.0, 15.0, 15.0, 15.0)
#: panda-python derives damping as ratio * 2 * sqrt(K) per axis with one ratio for all
#: six; 0.675 gives DESIGN's 37 Ns/m translational (rotational becomes 5.2 Nms/rad,
#: more than DESIGN's 2: panda-python cannot set the two separately).
DESIGN_DAMPING_RATIO = 0.675
#: panda-python's null-space term has one stiffness for all joints; DESIGN's smallest
#: joint gain (joint 7, 10 Nm/rad) keeps every joint at or below its DESIGN stiffness.
DESIGN_NULLSPACE_STIFFNESS = 10.0

LED_KINDS = ("manual", "serial")
#: the start_joints key of the calibration start
CALIBRATION = "calibration"
TABLES = ("robot", "tool", "start_joints", "workspace", "cameras", "sts", "led")


@dataclass(frozen=True)
class RobotSection:
    ip: str
    module: str = "panda_py"
    stiffness: tuple[float, ...] = DESIGN_STIFFNESS
    damping_ratio: float = DESIGN_DAMPING_RATIO
    nullspace_stiffness: float = DESIGN_NULLSPACE_STIFFNESS
    speed_factor: float = 0.2  # joint-space moves, fraction of the robot's top speed
    freedrive_damping: tuple[float, ...] = (0.0,) * 7  # Nms/rad per joint in freedrive


@dataclass(frozen=True)
class CameraSpec:
    """source: an int device index, a V4L2 path (``/dev/video2``) or a video file (a
    :class:`~pathlib.Path`, resolved). width, height: px of the frames the rig gets."""

    name: str
    source: int | str | Path
    width: int
    height: int
    loop: bool = True

    @property
    def kind(self) -> str:
        if isinstance(self.source, int):
            return "device"
        return "file" if isinstance(self.source, Path) else "v4l2"

    @property
    def size(self) -> tuple[int, int]:
        return (self.width, self.height)


@dataclass(frozen=True)
class LedSpec:
    """The STS LED switch. ``manual``: someone switches the LEDs by hand (the studio
    only logs the mode). ``serial``: ``visual``/``tactile`` are written to ``port``;
    ``query`` (if set) is written by ``rig check`` and must be answered with a line
    containing ``reply`` (any line when ``reply`` is empty) within ``timeout_s``.
    ``open_delay_s``: wait after opening the port before the first command (many
    microcontroller boards reset when their port opens)."""

    kind: Literal["manual", "serial"] = "manual"
    port: str | None = None
    baud: int = 115200
    visual: str = "V\n"
    tactile: str = "T\n"
    query: str = ""
    reply: str = ""
    timeout_s: float = 0.5
    open_delay_s: float = 0.0
    module: str = "serial"


@dataclass(frozen=True)
class RigFile:
    """A validated rig description (see the module docstring)."""

    path: Path
    robot: RobotSection
    tool_offset_pos: tuple[float, float, float] = (0.0, 0.0, 0.16)
    tool_offset_quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    start_joints: dict[str, tuple[float, ...]] = field(default_factory=dict)
    box_lower: tuple[float, float, float] = SafetyLimits.box_lower
    box_upper: tuple[float, float, float] = SafetyLimits.box_upper
    cameras: dict[str, CameraSpec] = field(default_factory=dict)
    sts: StsConfig = field(default_factory=lambda: PRESETS["real"])
    led: LedSpec = field(default_factory=LedSpec)

    def safety_limits(self, base: SafetyLimits | None = None) -> SafetyLimits:
        """``base`` (default limits) with this rig's workspace box."""
        import dataclasses

        return dataclasses.replace(
            base or SafetyLimits(), box_lower=self.box_lower, box_upper=self.box_upper
        )


# ---------------------------------------------------------------- reading helpers
class _Table:
    """One TOML table being read: every key taken is checked; leftovers are refused."""

    def __init__(self, data: Any, where: str, known: tuple[str, ...]) -> None:
        if not isinstance(data, dict):
            raise RigFileError(f"{where}: must be a table ([{where}]), got {data!r}")
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise RigFileError(
                f"{where}: unknown key{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(unknown)}; valid: {', '.join(known)}"
            )
        self.data = data
        self.where = where

    def name(self, key: str) -> str:
        return f"{self.where}.{key}"

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: float, *, low: float | None = None, high=None) -> float:
        if key not in self.data:
            return default
        return _number(self.data[key], self.name(key), low=low, high=high)

    def integer(self, key: str, default: int, *, low: int, high: int) -> int:
        if key not in self.data:
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
            raise RigFileError(f"{self.name(key)}: must be an integer in {low}..{high}, got {v!r}")
        return v

    def text(self, key: str, default: str | None, *, required: bool = False) -> str | None:
        if key not in self.data:
            if required:
                raise RigFileError(f"{self.name(key)}: is required")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            raise RigFileError(f"{self.name(key)}: must be a string, got {v!r}")
        return v

    def choice(self, key: str, default: str, choices: tuple[str, ...]) -> str:
        v = self.text(key, default)
        if v not in choices:
            raise RigFileError(f"{self.name(key)}: {v!r} is not valid; valid: {', '.join(choices)}")
        return v

    def vector(self, key: str, default: tuple[float, ...], n: int, what: str) -> tuple[float, ...]:
        if key not in self.data:
            return default
        return _vector(self.data[key], self.name(key), n, what)

    def boolean(self, key: str, default: bool) -> bool:
        v = self.data.get(key, default)
        if not isinstance(v, bool):
            raise RigFileError(f"{self.name(key)}: must be true or false, got {v!r}")
        return v


def _number(v: Any, where: str, *, low: float | None = None, high: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise RigFileError(f"{where}: must be a finite number, got {v!r}")
    if (low is not None and v < low) or (high is not None and v > high):
        bounds = f"{low if low is not None else '-inf'}..{high if high is not None else 'inf'}"
        raise RigFileError(f"{where}: {v} is out of range; valid: {bounds}")
    return float(v)


def _vector(v: Any, where: str, n: int, what: str) -> tuple[float, ...]:
    if not isinstance(v, list) or len(v) != n:
        raise RigFileError(f"{where}: must be a list of {n} numbers ({what}), got {v!r}")
    return tuple(_number(x, f"{where}[{i}]") for i, x in enumerate(v))


# ---------------------------------------------------------------- sections
def _robot(data: Any) -> RobotSection:
    t = _Table(
        data,
        "robot",
        (
            "ip",
            "module",
            "stiffness",
            "damping_ratio",
            "nullspace_stiffness",
            "speed_factor",
            "freedrive_damping",
        ),
    )
    ip = t.text("ip", None, required=True)
    assert ip is not None
    if not ip.strip():
        raise RigFileError("robot.ip: must name the robot's FCI address (e.g. 172.16.0.2)")
    stiffness = t.vector("stiffness", DESIGN_STIFFNESS, 6, "N/m x, y, z; Nm/rad rx, ry, rz")
    if any(k < 0 for k in stiffness):
        raise RigFileError(f"robot.stiffness: must be >= 0 on every axis, got {list(stiffness)}")
    damping = t.vector("freedrive_damping", (0.0,) * 7, 7, "Nms/rad per joint")
    if any(d < 0 for d in damping):
        raise RigFileError(f"robot.freedrive_damping: must be >= 0, got {list(damping)}")
    return RobotSection(
        ip=ip.strip(),
        module=t.text("module", "panda_py") or "panda_py",
        stiffness=stiffness,
        damping_ratio=t.number("damping_ratio", DESIGN_DAMPING_RATIO, low=0.0, high=2.0),
        nullspace_stiffness=t.number(
            "nullspace_stiffness", DESIGN_NULLSPACE_STIFFNESS, low=0.0, high=100.0
        ),
        speed_factor=t.number("speed_factor", 0.2, low=0.01, high=1.0),
        freedrive_damping=damping,
    )


def _camera(name: str, data: Any, folder: Path) -> CameraSpec:
    t = _Table(data, f"cameras.{name}", ("source", "width", "height", "loop"))
    if not t.has("source"):
        raise RigFileError(
            f"cameras.{name}.source: is required (a device index like 0, a V4L2 path like "
            "/dev/video2, or a video file)"
        )
    raw = t.data["source"]
    source: int | str | Path
    if isinstance(raw, bool) or not isinstance(raw, int | str):
        raise RigFileError(
            f"cameras.{name}.source: must be a device index, a /dev/video path or a video "
            f"file, got {raw!r}"
        )
    if isinstance(raw, int):
        if raw < 0:
            raise RigFileError(f"cameras.{name}.source: a device index must be >= 0, got {raw}")
        source = raw
    elif raw.startswith("/dev/"):
        source = raw
    else:
        path = (folder / raw).expanduser().resolve()
        if not path.is_file():
            raise RigFileError(
                f"cameras.{name}.source: video file {str(path)!r} does not exist (give a "
                "device index, a /dev/video path, or an existing video file)"
            )
        source = path
    # the wrist camera as the twin renders it; the STS as the real sensor delivers it
    real = PRESETS["real"]
    default_w, default_h = (
        (IMAGE_WIDTH, IMAGE_HEIGHT) if name == "wrist" else (real.image_width, real.image_height)
    )
    return CameraSpec(
        name=name,
        source=source,
        width=t.integer("width", default_w, low=16, high=4096),
        height=t.integer("height", default_h, low=16, high=4096),
        loop=t.boolean("loop", True),
    )


def _cameras(data: Any, folder: Path) -> dict[str, CameraSpec]:
    t = _Table(data, "cameras", CAMERAS)
    return {name: _camera(name, t.data[name], folder) for name in CAMERAS if t.has(name)}


def _sts(data: Any) -> StsConfig:
    import dataclasses

    fields = tuple(f.name for f in dataclasses.fields(StsConfig))
    t = _Table(data, "sts", ("preset", *fields))
    preset = t.choice("preset", "real", tuple(PRESETS))
    overrides = {k: v for k, v in t.data.items() if k != "preset"}
    try:
        return PRESETS[preset].replace(**overrides)
    except (ValueError, TypeError) as exc:  # StsConfig's ConfigError is a ValueError
        raise RigFileError(f"sts: {exc}") from None


def _led(data: Any) -> LedSpec:
    t = _Table(
        data,
        "led",
        (
            "kind",
            "port",
            "baud",
            "visual",
            "tactile",
            "query",
            "reply",
            "timeout_s",
            "open_delay_s",
            "module",
        ),
    )
    kind = t.choice("kind", "manual", LED_KINDS)
    port = t.text("port", None)
    if kind == "serial" and not port:
        raise RigFileError("led.port: is required for kind = 'serial' (e.g. /dev/ttyACM0)")
    visual = t.text("visual", "V\n") or ""
    tactile = t.text("tactile", "T\n") or ""
    if kind == "serial" and (not visual or not tactile or visual == tactile):
        raise RigFileError(
            "led.visual / led.tactile: must be two different, non-empty commands for the "
            f"serial switch, got {visual!r} and {tactile!r}"
        )
    return LedSpec(
        kind=kind,  # type: ignore[arg-type]
        port=port,
        baud=t.integer("baud", 115200, low=300, high=4_000_000),
        visual=visual,
        tactile=tactile,
        query=t.text("query", "") or "",
        reply=t.text("reply", "") or "",
        timeout_s=t.number("timeout_s", 0.5, low=0.01, high=10.0),
        open_delay_s=t.number("open_delay_s", 0.0, low=0.0, high=10.0),
        module=t.text("module", "serial") or "serial",
    )


def _start_joints(data: Any) -> dict[str, tuple[float, ...]]:
    t = _Table(data, "start_joints", (*TASKS, CALIBRATION))
    limits = SafetyLimits()
    out = {}
    for task, q in t.data.items():
        v = _vector(q, f"start_joints.{task}", 7, "joint angles in rad")
        for i, a in enumerate(v):
            if not limits.joint_lower[i] < a < limits.joint_upper[i]:
                raise RigFileError(
                    f"start_joints.{task}[{i}]: {a} rad is outside joint {i + 1}'s limits "
                    f"{limits.joint_lower[i]}..{limits.joint_upper[i]} rad"
                )
        out[task] = v
    return out


def parse_rigfile(data: dict[str, Any], path: Path) -> RigFile:
    """Validate parsed TOML ``data`` (from the file at ``path``) into a :class:`RigFile`."""
    top = _Table(data, "rig file", TABLES)
    if not top.has("robot"):
        raise RigFileError("robot: the [robot] table is required (with at least ip = ...)")
    folder = path.parent
    tool = _Table(top.data.get("tool", {}), "tool", ("offset_pos", "offset_quat"))
    offset_pos = tool.vector("offset_pos", (0.0, 0.0, 0.16), 3, "x, y, z in m")
    offset_quat = tool.vector("offset_quat", (1.0, 0.0, 0.0, 0.0), 4, "unit quaternion w, x, y, z")
    norm = math.sqrt(sum(x * x for x in offset_quat))
    if abs(norm - 1.0) > 1e-3:
        raise RigFileError(
            f"tool.offset_quat: must have unit norm (w, x, y, z), got norm {norm:.4f}"
        )
    ws = _Table(top.data.get("workspace", {}), "workspace", ("lower", "upper"))
    lower = ws.vector("lower", SafetyLimits.box_lower, 3, "x, y, z in m")
    upper = ws.vector("upper", SafetyLimits.box_upper, 3, "x, y, z in m")
    bad = [a for i, a in enumerate("xyz") if not lower[i] < upper[i]]
    if bad:
        raise RigFileError(
            f"workspace: lower must be below upper on every axis; not on {', '.join(bad)} "
            f"(lower {list(lower)}, upper {list(upper)})"
        )
    cameras = _cameras(top.data.get("cameras", {}), folder)
    sts = _sts(top.data.get("sts", {}))
    if "sts" in cameras and not sts.resize and cameras["sts"].size != sts.size:
        cam = cameras["sts"]
        raise RigFileError(
            f"cameras.sts: frames of {cam.width}x{cam.height} px do not match the STS "
            f"config's {sts.image_width}x{sts.image_height} px; set cameras.sts.width/height "
            "to the STS size or sts.resize = true"
        )
    return RigFile(
        path=path,
        robot=_robot(top.data["robot"]),
        tool_offset_pos=tuple(offset_pos),  # type: ignore[arg-type]
        tool_offset_quat=tuple(x / norm for x in offset_quat),  # type: ignore[arg-type]
        start_joints=_start_joints(top.data.get("start_joints", {})),
        box_lower=tuple(lower),  # type: ignore[arg-type]
        box_upper=tuple(upper),  # type: ignore[arg-type]
        cameras=cameras,
        sts=sts,
        led=_led(top.data.get("led", {})),
    )


def load_rigfile(path: str | Path) -> RigFile:
    """Read and validate the rig file at ``path``; RigFileError says what is wrong."""
    p = Path(path).expanduser().resolve()
    try:
        text = p.read_text()
    except OSError as exc:
        raise RigFileError(f"cannot read the rig file {str(p)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RigFileError(f"{p.name}: not valid TOML: {exc}") from None
    try:
        return parse_rigfile(data, p)
    except RigFileError as exc:
        raise RigFileError(f"{p.name}: {exc}") from None
