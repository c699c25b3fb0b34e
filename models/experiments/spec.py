"""An experiment spec: which cells to train and evaluate, as data.

A cell is one training run followed by one evaluation: (task, dataset variant,
observation set, mode handling, demo count, training seed). The spec is the grid's axes
plus the settings every cell shares (training profile and steps, test episodes and test
seeds). It is read from a TOML or JSON file (the field names below; lists for the
axes), given as a preset name, or built from flags, and it checks itself: every problem
is listed with what would be valid, and test seeds that overlap the demo seeds are
refused (a policy tested on the start poses it was taught from proves nothing).

Axes:

- ``variants``: ``fm`` (force-matched replays) or ``nofm`` (plain replays of the same raw
  demos). Which replays a variant's dataset keeps is ``keep_failed``: by default the
  no-FM dataset keeps its failed replays too, as the paper trains on that suboptimal data
  (its section 9), and the FM dataset keeps its successes.
- ``observations``: named sets of :data:`models.observations.OBSERVATION_SETS`
  (``all``, ``wrist+pose``, ``sts+pose``, ``wrist`` ...).
- ``modes``: ``switch`` (the policy outputs the STS mode; trained on replays labelled by
  ``labels``: the twin's first contact, or copied from the demo's earlier replay),
  ``tactile`` or ``visual`` (the sensor held in one mode throughout, replay and rollout).
- ``demos``: the first N successful raw demos of each task; ``seeds``: training seeds.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from backend.workflows.requests import MAX_SEED, Problems
from models.request import RequestError

VARIANTS = ("fm", "nofm")
MODES = ("switch", "tactile", "visual")
LABELS = ("first_contact", "copy")
CALIBRATIONS = ("full", "quick")
MAX_CELLS = 10_000
MAX_NAME = 24  # dataset names are built from it (64 characters at most)


@dataclass(frozen=True)
class Cell:
    """One training run and its evaluation."""

    task: str
    variant: str
    observations: str
    mode: str
    demos: int
    seed: int

    @property
    def group(self) -> tuple[str, str, str, str, int]:
        """The cell without its seed: the seeds of a group are averaged."""
        return (self.task, self.variant, self.observations, self.mode, self.demos)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def label(self) -> str:
        return (
            f"{self.task}/{self.variant}/{self.observations}/{self.mode}/"
            f"{self.demos}demos/seed{self.seed}"
        )


@dataclass(frozen=True, kw_only=True)
class ExperimentSpec:
    name: str = field(metadata={"help": "experiment name (letters, digits, '_', '-')"})
    tasks: tuple[str, ...] = field(
        default=("GlassKnobOpen",), metadata={"help": "tasks (each gets its own demos)"}
    )
    variants: tuple[str, ...] = field(
        default=VARIANTS, metadata={"help": f"dataset variants: {', '.join(VARIANTS)}"}
    )
    observations: tuple[str, ...] = field(
        default=("all",), metadata={"help": "observation sets (named sets)"}
    )
    modes: tuple[str, ...] = field(
        default=("switch",), metadata={"help": f"mode handling: {', '.join(MODES)}"}
    )
    demos: tuple[int, ...] = field(default=(10,), metadata={"help": "demo counts"})
    seeds: tuple[int, ...] = field(default=(0, 1, 2), metadata={"help": "training seeds"})
    profile: str = field(default="cpu-small", metadata={"help": "training profile"})
    steps: int | None = field(default=None, metadata={"help": "override the profile's steps"})
    episodes: int = field(default=10, metadata={"help": "test episodes per cell"})
    test_seed: int = field(default=1000, metadata={"help": "test episode i uses test_seed + i"})
    demo_seed: int = field(default=0, metadata={"help": "first raw demo seed"})
    labels: str = field(
        default="first_contact", metadata={"help": f"switch labels: {', '.join(LABELS)}"}
    )
    keep_failed: tuple[str, ...] = field(
        default=("nofm",), metadata={"help": "variants whose datasets keep failed replays"}
    )
    calibration: str = field(
        default="full",
        metadata={"help": "calibration run when the store has no active one: full, quick"},
    )
    max_steps: int | None = field(
        default=None, metadata={"help": "cut each test episode (checks only)"}
    )
    skill_noise: float = field(default=0.3, metadata={"help": "scripted demonstrator's noise"})
    cpus_per_cell: float = field(default=1.0, metadata={"help": "CPUs a cell asks Ray for"})
    gpus_per_cell: float = field(default=0.0, metadata={"help": "GPUs a cell asks Ray for"})
    device: str = field(default="auto", metadata={"help": "training device: auto, cpu, cuda"})
    description: str = field(default="", metadata={"help": "what the experiment is for"})

    def __post_init__(self) -> None:
        from models.devices import DEVICES
        from models.observations import OBSERVATION_SETS
        from models.profiles import PROFILES
        from models.request import MAX_EPISODES
        from sim.tasks import MAX_STEPS, TASKS

        p = Problems()
        for name in ("tasks", "variants", "observations", "modes", "demos", "seeds"):
            value = getattr(self, name)
            if isinstance(value, str | int):
                value = (value,)
            if not isinstance(value, list | tuple) or not value:
                p.add(name, f"must be a non-empty list, got {value!r}")
                continue
            if len(set(value)) != len(value):
                p.add(name, f"{list(value)} lists a value twice")
            object.__setattr__(self, name, tuple(value))
        if not isinstance(self.keep_failed, list | tuple):
            p.add("keep_failed", f"must be a list of variants, got {self.keep_failed!r}")
        else:
            object.__setattr__(self, "keep_failed", tuple(self.keep_failed))
        p.raise_if_any(RequestError)
        if not isinstance(self.name, str) or not _valid_name(self.name):
            p.add(
                "name",
                f"{self.name!r} is not valid: 1-{MAX_NAME} letters, digits, '_' or '-', "
                "starting with a letter or digit",
            )
        _choices(p, "tasks", self.tasks, TASKS, "tasks")
        _choices(p, "variants", self.variants, VARIANTS, "variants")
        _choices(p, "observations", self.observations, OBSERVATION_SETS, "observation sets")
        _choices(p, "modes", self.modes, MODES, "modes")
        _choices(p, "keep_failed", self.keep_failed, VARIANTS, "variants")
        for n in self.demos:
            p.whole("demos", n, 1, 500)
        for s in self.seeds:
            p.whole("seeds", s, 0, MAX_SEED)
        if self.profile not in PROFILES:
            p.choice("profile", self.profile, PROFILES, "profile")
        p.whole("steps", self.steps, 1, 1_000_000, optional=True)
        p.whole("episodes", self.episodes, 1, MAX_EPISODES)
        p.whole("test_seed", self.test_seed, 0, MAX_SEED)
        p.whole("demo_seed", self.demo_seed, 0, MAX_SEED)
        p.choice("labels", self.labels, LABELS, "label")
        p.choice("calibration", self.calibration, CALIBRATIONS, "calibration")
        p.whole("max_steps", self.max_steps, 1, MAX_STEPS, optional=True)
        if not _number(self.skill_noise) or not 0 <= self.skill_noise <= 1:
            p.add("skill_noise", f"{self.skill_noise!r} must be a number in 0..1")
        if not _number(self.cpus_per_cell) or not 0 < self.cpus_per_cell <= 256:
            p.add("cpus_per_cell", f"{self.cpus_per_cell!r} must be a number in (0, 256]")
        if not _number(self.gpus_per_cell) or not 0 <= self.gpus_per_cell <= 64:
            p.add("gpus_per_cell", f"{self.gpus_per_cell!r} must be a number in 0..64")
        if not isinstance(self.device, str) or self.device.split(":")[0] not in DEVICES:
            p.add("device", f"{self.device!r} is not a device; valid devices: {', '.join(DEVICES)}")
        p.text("description", self.description or "-", max_length=2000)
        if not p.items:
            demo = set(self.demo_seeds())
            test = set(self.test_seeds())
            if demo & test:
                lo, hi = min(demo & test), max(demo & test)
                p.add(
                    "test_seed",
                    f"test seeds {self.test_seed}..{self.test_seed + self.episodes - 1} overlap "
                    f"the demo seeds {self.demo_seed}..{max(demo)} (at {lo}..{hi}); test "
                    f"from {max(demo) + 1} or later",
                )
            if len(self.cells()) > MAX_CELLS:
                p.add("axes", f"{len(self.cells())} cells; at most {MAX_CELLS}")
        p.raise_if_any(RequestError)

    # ------------------------------------------------------------ the grid
    def demo_seeds(self) -> range:
        """The seeds the raw demos may use: up to twice the largest demo count, since a
        scripted demo can fail (the first N successes are a cell's N demos)."""
        return range(self.demo_seed, self.demo_seed + 2 * max(self.demos))

    def test_seeds(self) -> list[int]:
        return [self.test_seed + i for i in range(self.episodes)]

    def cells(self) -> list[Cell]:
        return [
            Cell(t, v, o, m, d, s)
            for t in self.tasks
            for v in self.variants
            for o in self.observations
            for m in self.modes
            for d in self.demos
            for s in self.seeds
        ]

    def settings(self) -> dict[str, Any]:
        """What every cell shares and its result depends on (part of each cell's key)."""
        keys = ("profile", "steps", "episodes", "test_seed", "demo_seed", "labels", "max_steps")
        out: dict[str, Any] = {k: getattr(self, k) for k in keys}
        out["skill_noise"] = self.skill_noise
        out["keep_failed"] = sorted(self.keep_failed)
        return out

    def cell_key(self, cell: Cell) -> str:
        """A cell's identity across runs of this experiment: its axes and the settings
        that make its result. A spec that changes a setting makes new cells."""
        digest = hashlib.sha1(json.dumps(self.settings(), sort_keys=True).encode()).hexdigest()[:10]
        return f"{cell.label()}#{digest}"

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ExperimentSpec:
        if not isinstance(data, dict):
            raise RequestError(f"an experiment spec is an object of fields, got {data!r}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise RequestError(
                problems=[
                    ("spec", f"unknown fields {unknown}; valid fields: {', '.join(sorted(known))}")
                ]
            )
        if "name" not in data:
            raise RequestError(problems=[("name", "the spec needs a name")])
        return cls(**data)

    @classmethod
    def from_file(cls, path: Path | str) -> ExperimentSpec:
        """A TOML (``.toml``) or JSON (``.json``) file of the fields."""
        path = Path(path)
        if not path.is_file():
            raise RequestError(problems=[("spec", f"no file at {path}")])
        text = path.read_text()
        try:
            if path.suffix == ".toml":
                data = tomllib.loads(text)
            elif path.suffix == ".json":
                data = json.loads(text)
            else:
                raise RequestError(
                    problems=[("spec", f"{path.name}: give a .toml or .json spec file")]
                )
        except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
            raise RequestError(problems=[("spec", f"{path}: {exc}")]) from None
        return cls.from_dict(data)


def _valid_name(name: str) -> bool:
    import re

    return bool(re.fullmatch(rf"[A-Za-z0-9][A-Za-z0-9_-]{{0,{MAX_NAME - 1}}}", name))


def _number(x: Any) -> bool:
    import math

    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _choices(p: Problems, name: str, values: tuple, valid: Any, noun: str) -> None:
    bad = [v for v in values if v not in valid]
    if bad:
        p.add(name, f"unknown {noun} {bad}; valid {noun}: {', '.join(map(str, valid))}")


# ---------------------------------------------------------------- presets
#: the paper's protocol (section 9): 20k steps of the paper profile, 3 seeds, 10 test
#: episodes per trained seed, the four tasks
_PAPER: dict[str, Any] = dict(
    tasks=("FlatHandleOpen", "FlatHandleClose", "GlassKnobOpen", "GlassKnobClose"),
    profile="paper",
    seeds=(0, 1, 2),
    episodes=10,
    demos=(20,),
    cpus_per_cell=2.0,
    gpus_per_cell=1.0,
)
PRESETS: dict[str, ExperimentSpec] = {}


def _preset(spec: ExperimentSpec) -> None:
    PRESETS[spec.name] = spec


def _build_presets() -> None:
    _preset(
        ExperimentSpec(
            name="paper-fm",
            variants=("fm", "nofm"),
            observations=("all",),
            modes=("switch",),
            description="the paper's force-matching comparison: FM against no-FM, all "
            "modalities, mode switching, 20 demos",
            **_PAPER,
        )
    )
    _preset(
        ExperimentSpec(
            name="paper-modalities",
            variants=("fm",),
            observations=("all", "wrist+pose", "sts+pose", "wrist"),
            modes=("switch", "tactile", "visual"),
            description="the paper's observation and mode ablations on force-matched data",
            **_PAPER,
        )
    )
    _preset(
        ExperimentSpec(
            name="paper-demos",
            **{
                **_PAPER,
                "demos": (5, 10, 15, 20),
                "variants": ("fm",),
                "observations": ("all", "wrist+pose"),
            },
            description="success against demo count, with and without the STS",
        )
    )
    _preset(
        ExperimentSpec(
            name="cpu-fm-sts",
            tasks=("GlassKnobOpen", "FlatHandleOpen"),
            variants=("fm", "nofm"),
            observations=("all", "wrist+pose"),
            modes=("switch",),
            demos=(10,),
            seeds=(0, 1, 2),
            profile="cpu-small",
            steps=1000,
            episodes=20,
            cpus_per_cell=1.0,
            description="a reduced protocol for a 2-core CPU: FM against no-FM and "
            "wrist+STS+pose against wrist+pose on two open tasks",
        )
    )
    _preset(
        ExperimentSpec(
            name="smoke",
            tasks=("GlassKnobOpen",),
            variants=("fm", "nofm"),
            observations=("no-sts",),
            modes=("switch",),
            demos=(2,),
            seeds=(0,),
            profile="cpu-small",
            steps=2,
            episodes=2,
            max_steps=4,
            calibration="quick",
            description="seconds, for tests: two variants, one tiny model each",
        )
    )


_build_presets()


def preset(preset_name: str, /, **overrides: Any) -> ExperimentSpec:
    """A preset by name (with fields overridden); RequestError listing the presets."""
    if preset_name not in PRESETS:
        raise RequestError(
            problems=[
                (
                    "preset",
                    f"unknown preset {preset_name!r}; valid presets: {', '.join(PRESETS)}",
                )
            ]
        )
    base = PRESETS[preset_name]
    return replace(base, **overrides) if overrides else base
