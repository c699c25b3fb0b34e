"""One typed request per workflow: what to run, with the one set of defaults.

Each workflow (calibrate, collect, replay, variants, experiment; train and evaluate are in
:mod:`models.request`) is a frozen dataclass that checks itself in ``__post_init__`` and
raises :class:`sim.configs.ConfigError` listing every problem with what would be valid
(``problems``: ``(field, problem)`` pairs). The surfaces are derived from them:

- the command line (:mod:`backend.workflows.cli`, :mod:`studio.cli_options`): one option
  per field; field metadata ``help``, ``positional``, ``flag`` (the option's name when it
  is not the field's, e.g. ``--fm`` for ``force_matching``) and ``cli=False`` (a field
  the command line does not offer);
- the HTTP bodies (:mod:`backend.api.schemas.requests`): a strict pydantic model per
  request, whose validation builds the request (so a 422 says the same as the CLI);
- the job configs (``POST /jobs``): ``Request.from_config(config)``.

Backend layer: imports only ``backend`` and ``sim``, and ``models`` imports it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

from sim.configs import ConfigError
from sim.tasks import MAX_STEPS

MAX_SEED = 2**31 - 1
MAX_ID = 2**62  # row ids (as the HTTP routes bound them)
MAX_TEACH_STEPS = 600  # an operator's demo: at most 60 s at 10 Hz
DEFAULT_TASK = "GlassKnobOpen"  # the task a scripted demo teaches when none is named

Axis = Literal["x", "y", "z", "tz"]
AXES: tuple[str, ...] = ("x", "y", "z", "tz")
#: where a replay's mode-switch label comes from, for replays of a whole dataset
ReplayLabels = Literal["first_contact", "copy", "tactile", "visual"]
REPLAY_LABELS: tuple[str, ...] = ("first_contact", "copy", "tactile", "visual")
#: ... and for one replay with an operator watching: also ``operator``, the lease
#: holder's Mode switch (``POST /rig/mode-switch``, the Replay tab's button or M key)
EpisodeReplayLabels = Literal["first_contact", "copy", "tactile", "visual", "operator"]
EPISODE_REPLAY_LABELS: tuple[str, ...] = (*REPLAY_LABELS, "operator")
SPEED_RANGE = (0.25, 1.0)  # replay speed, times the rig's (real time on the robot)
MAX_COUNT_IN_S = 10.0
Variant = Literal["no_fm", "fm", "tactile_only", "visual_only"]
VARIANTS: tuple[str, ...] = ("no_fm", "fm", "tactile_only", "visual_only")

R = TypeVar("R")


class Problems:
    """Collects ``(field, problem)`` pairs so that one error lists them all."""

    def __init__(self) -> None:
        self.items: list[tuple[str, str]] = []

    def add(self, name: str, problem: str) -> None:
        self.items.append((name, problem))

    def whole(
        self, name: str, value: Any, lo: int, hi: int | None = None, *, optional: bool = False
    ) -> None:
        """``value`` must be an int (not a bool) in ``lo..hi`` (None: no upper bound)."""
        span = f"{lo} to {hi}" if hi is not None else f"{lo} or more"
        if value is None:
            if not optional:
                self.add(name, f"is missing; give a whole number {span}")
        elif isinstance(value, bool) or not isinstance(value, int):
            self.add(name, f"must be a whole number {span}, got {value!r}")
        elif value < lo:
            count = " (a positive count)" if lo == 1 else ""
            self.add(name, f"must be at least {lo}{count}; give a whole number {span}, got {value}")
        elif hi is not None and value > hi:
            self.add(name, f"must be at most {hi}; give a whole number {span}, got {value}")

    def choice(self, name: str, value: Any, valid: Iterable[Any], noun: str) -> None:
        """``value`` must be one of ``valid``; the message lists them (``valid <noun>s:``)."""
        valid = tuple(valid)
        if value not in valid:
            self.add(name, f"{value!r} is not a {noun}; valid {noun}s: {', '.join(valid)}")

    def text(self, name: str, value: Any, *, optional: bool = False, max_length: int = 64) -> None:
        if value is None and optional:
            return
        if not isinstance(value, str) or not value or len(value) > max_length:
            self.add(name, f"must be a name of 1 to {max_length} characters, got {value!r}")

    def raise_if_any(self, error: type[ConfigError] = ConfigError) -> None:
        if self.items:
            raise error(problems=self.items)


def from_config(
    cls: type[R], config: Any, *, what: str, error: type[ConfigError] = ConfigError
) -> R:
    """Build request ``cls`` from a job config (a JSON object): ``error`` for a
    non-object, unknown keys, missing required keys, or the request's own problems."""
    if not isinstance(config, Mapping):
        raise error(f"a {what} config is a JSON object, got {type(config).__name__}")
    init = [f for f in dataclasses.fields(cls) if f.init]  # type: ignore[arg-type]
    names = [f.name for f in init]
    unknown = sorted(set(config) - set(names))
    if unknown:
        raise error(f"unknown {what} config keys {unknown}; valid keys: {', '.join(names)}")
    missing = [
        f.name
        for f in init
        if f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
        and f.name not in config
    ]
    if missing:
        raise error(f"{what} config lacks {missing}; valid keys: {', '.join(names)}")
    return cls(**dict(config))


def check_task(p: Problems, task: Any) -> None:
    from sim.tasks import TASKS

    p.choice("task", task, TASKS, "task")


def _help(text: str, **more: Any) -> dict[str, Any]:
    return {"help": text, **more}


@dataclass(frozen=True, kw_only=True)
class CalibrateRequest:
    """The autonomous calibration (DESIGN.md section 6): run, fit, store.

    ``accept`` is on by default on every surface (CLI and HTTP): both run unattended, and
    a replay with force matching (its default) needs an active calibration. The UI's
    Calibrate tab asks instead (Accept / Reject after the plots); over HTTP
    ``accept: false`` stores the fit inactive, for ``POST /calibrations/{id}/activate``.
    """

    seed: int = field(default=0, metadata=_help("seed of the start perturbations"))
    accept: bool = field(default=True, metadata=_help("make the fit the active calibration"))
    axes: tuple[Axis, ...] = field(default=("z",), metadata=_help("force-matched axes"))

    def __post_init__(self) -> None:
        p = Problems()
        p.whole("seed", self.seed, 0, MAX_SEED)
        if not isinstance(self.accept, bool):
            p.add("accept", f"must be true or false, got {self.accept!r}")
        if not isinstance(self.axes, tuple | list) or not self.axes:
            p.add("axes", f"must be one or more of {', '.join(AXES)}, got {self.axes!r}")
        else:
            object.__setattr__(self, "axes", tuple(self.axes))
            bad = [a for a in self.axes if a not in AXES]
            if bad:
                p.add("axes", f"unknown axes {bad}; valid: {', '.join(AXES)}")
        p.raise_if_any()


@dataclass(frozen=True, kw_only=True)
class ScriptedDemoRequest:
    """One scripted raw demo on the twin: reset ``task`` at ``seed``, let the twin's
    virtual human teach it (the unit of :class:`CollectRequest`)."""

    task: str = field(default=DEFAULT_TASK, metadata=_help("task to demonstrate"))
    seed: int = field(default=0, metadata=_help("seed of the (first) demo: demo i uses seed + i"))

    def __post_init__(self) -> None:
        p = Problems()
        self._check(p)
        p.raise_if_any()

    def _check(self, p: Problems) -> None:
        check_task(p, self.task)
        p.whole("seed", self.seed, 0, MAX_SEED)


@dataclass(frozen=True, kw_only=True)
class TeachRequest:
    """One raw demo taught by the operator (the rig program ``teach``), from wherever the
    arm is: reset the task first (``POST /rig/reset``)."""

    task: str = field(default=DEFAULT_TASK, metadata=_help("task being taught"))
    seed: int | None = field(
        default=None, metadata=_help("the reset's seed, recorded with the demo")
    )
    max_steps: int = field(
        default=MAX_STEPS, metadata=_help("steps (0.1 s) before the demo ends by itself")
    )

    def __post_init__(self) -> None:
        p = Problems()
        check_task(p, self.task)
        p.whole("seed", self.seed, 0, MAX_SEED, optional=True)
        p.whole("max_steps", self.max_steps, 1, MAX_TEACH_STEPS)
        p.raise_if_any()


@dataclass(frozen=True, kw_only=True)
class CollectRequest(ScriptedDemoRequest):
    """Scripted raw demos of one task, stored as a dataset (seeds seed .. seed+demos-1)."""

    demos: int = field(default=20, metadata=_help("number of scripted demos"))
    dataset: str | None = field(default=None, metadata=_help("dataset name (default raw-<task>)"))
    skill_noise: float = field(default=0.3, metadata=_help("scripted human's skill noise, 0..1"))
    keep_failed: bool = field(default=False, metadata=_help("also put failed demos in the dataset"))
    physics_seed: int | None = field(
        default=None,
        metadata=_help(
            "draw the twin's uncertain physics (sim.physics_domain) per demo from this "
            "seed, recorded with each episode (default: nominal physics)"
        ),
    )

    def _check(self, p: Problems) -> None:
        super()._check(p)
        p.whole("demos", self.demos, 1)
        p.text("dataset", self.dataset, optional=True)
        noise = self.skill_noise
        if isinstance(noise, bool) or not isinstance(noise, int | float) or not 0 <= noise <= 1:
            p.add("skill_noise", f"must be between 0 and 1, got {noise!r}")
        p.whole("physics_seed", self.physics_seed, 0, MAX_SEED, optional=True)

    @property
    def dataset_name(self) -> str:
        return self.dataset or f"raw-{self.task}"


@dataclass(frozen=True, kw_only=True)
class ReplayOptions:
    """How raw demos are replayed: force matching (with the active calibration) or not,
    and where the mode-switch label comes from."""

    force_matching: bool = field(
        default=True,
        metadata=_help("force matching with the active calibration", flag="fm"),
    )
    labels: ReplayLabels = field(
        default="first_contact",
        metadata=_help(
            "where the mode-switch label comes from: the raw demo's first contact, a copy "
            "of an earlier replay's switch, or a fixed mode"
        ),
    )

    def __post_init__(self) -> None:
        p = Problems()
        self._check(p)
        p.raise_if_any()

    _label_sources = REPLAY_LABELS

    def _check(self, p: Problems) -> None:
        if not isinstance(self.force_matching, bool):
            p.add("force_matching", f"must be true or false, got {self.force_matching!r}")
        p.choice("labels", self.labels, self._label_sources, "label source")


@dataclass(frozen=True, kw_only=True)
class ReplayEpisodeRequest(ReplayOptions):
    """Replay one raw demo (the rig program ``replay``), perhaps with the operator
    pressing Mode switch."""

    raw_episode_id: int = field(metadata=_help("the raw demo to replay"))
    labels: EpisodeReplayLabels = field(  # type: ignore[assignment]
        default="first_contact",
        metadata=_help(
            "where the mode-switch label comes from: the raw demo's first contact, a copy "
            "of an earlier replay's switch, a fixed mode, or operator (the lease holder's "
            "Mode switch during the replay: POST /rig/mode-switch)"
        ),
    )
    speed: float = field(
        default=1.0,
        metadata=_help(
            f"replay speed, x real time ({SPEED_RANGE[0]} to 1; below 1 on the twin only)"
        ),
    )
    count_in_s: int = field(
        default=0,
        metadata=_help(f"seconds of count-in before the first step (0 to {MAX_COUNT_IN_S:.0f})"),
    )
    _label_sources = EPISODE_REPLAY_LABELS

    def _check(self, p: Problems) -> None:
        p.whole("raw_episode_id", self.raw_episode_id, 1, MAX_ID)
        lo, hi = SPEED_RANGE
        speed = self.speed
        if isinstance(speed, bool) or not isinstance(speed, int | float) or not lo <= speed <= hi:
            p.add("speed", f"must be a number {lo} to {hi} (x real time), got {speed!r}")
        p.whole("count_in_s", self.count_in_s, 0, int(MAX_COUNT_IN_S))
        super()._check(p)


@dataclass(frozen=True, kw_only=True)
class ReplayDatasetRequest(ReplayOptions):
    """Replay every raw demo of a dataset; the successful replays (with ``keep_failed``
    also the failed ones that ran to the end) become a new dataset."""

    dataset: str = field(metadata=_help("dataset of raw demos to replay", positional=True))
    out: str | None = field(default=None, metadata=_help("name of the dataset of replays"))
    keep_failed: bool = field(
        default=False,
        metadata=_help(
            "also put the replays that ran to the end but failed in the dataset (the paper's "
            "no-FM data is such suboptimal data; aborted replays never go in)"
        ),
    )

    def _check(self, p: Problems) -> None:
        p.text("dataset", self.dataset)
        p.text("out", self.out, optional=True)
        if not isinstance(self.keep_failed, bool):
            p.add("keep_failed", f"must be true or false, got {self.keep_failed!r}")
        super()._check(p)

    @property
    def out_name(self) -> str:
        return self.out or f"{self.dataset}-{'fm' if self.force_matching else 'nofm'}-{self.labels}"


@dataclass(frozen=True, kw_only=True)
class VariantsRequest:
    """Re-replay every raw demo behind a dataset as another variant (the ``variants`` job).

    ``no_fm``: no force matching, labels copied from the earlier replay of the same raw
    demo, else its first contact; ``fm``: force matching with the active calibration,
    labels likewise; ``tactile_only`` / ``visual_only``: the sensor stays in that mode, force
    matched when a calibration is active and ``force_matching`` is on.
    """

    dataset: str = field(
        metadata=_help("dataset of raw demos, or of replays (their raw demos)", positional=True)
    )
    variant: Variant = field(metadata=_help("which variant to replay"))
    out: str | None = field(
        default=None, metadata=_help("the new dataset's name (default <dataset>-<variant>)")
    )
    force_matching: bool = field(
        default=True,
        metadata=_help(
            "tactile_only / visual_only: force match if a calibration is active", flag="fm"
        ),
    )
    keep_failed: bool = field(
        default=False,
        metadata=_help(
            "also put the replays that ran to the end but failed in the new dataset (the "
            "paper's no-FM data is such suboptimal data; aborted replays never go in)"
        ),
    )

    def __post_init__(self) -> None:
        p = Problems()
        p.text("dataset", self.dataset)
        p.choice("variant", self.variant, VARIANTS, "variant")
        p.text("out", self.out, optional=True)
        for name in ("force_matching", "keep_failed"):
            if not isinstance(getattr(self, name), bool):
                p.add(name, f"must be true or false, got {getattr(self, name)!r}")
        p.raise_if_any()

    @classmethod
    def from_config(cls, config: Any) -> VariantsRequest:
        return from_config(cls, config, what="variants job")

    @property
    def out_name(self) -> str:
        return self.out or f"{self.dataset}-{self.variant}"


@dataclass(frozen=True, kw_only=True)
class ReplayFmRequest:
    """The replay experiment: with and without force matching, per task, on the twin;
    ``sweep`` runs it once per value of one uncertain physics parameter."""

    demos: int = field(default=20, metadata=_help("scripted demos per task"))
    tasks: tuple[str, ...] = field(
        default=("FlatHandleOpen", "FlatHandleClose", "GlassKnobOpen", "GlassKnobClose"),
        metadata=_help("tasks to run"),
    )
    seed: int = field(default=0, metadata=_help("first demo seed"))
    sweep: str | None = field(
        default=None,
        metadata=_help(
            "PARAM=V1,V2,...: run once per value of a physics parameter "
            "(sim.physics_domain), one row per value, and plot success against it"
        ),
    )

    def __post_init__(self) -> None:
        from sim.tasks import TASKS

        if self.sweep is not None:
            parse_sweep(self.sweep)  # its own message, with the valid parameters
        p = Problems()
        p.whole("demos", self.demos, 1)
        p.whole("seed", self.seed, 0, MAX_SEED)
        object.__setattr__(self, "tasks", tuple(self.tasks))
        bad = [t for t in self.tasks if t not in TASKS]
        if bad or not self.tasks:
            p.add("tasks", f"unknown tasks {bad}; valid tasks: {', '.join(TASKS)}")
        p.raise_if_any()


def parse_sweep(text: str) -> tuple[str, list[float]]:
    """``"PARAM=V1,V2,..."`` -> (PARAM, [V1, V2, ...]); ConfigError naming what is valid."""
    from sim.physics_domain import PHYSICS, parameter

    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not values.strip():
        raise ConfigError(
            f"--sweep takes PARAM=V1,V2,... (e.g. hinge_stiffness=4,8), got {text!r}; "
            f"valid parameters: {', '.join(PHYSICS)}"
        )
    p = parameter(name)
    try:
        parsed = [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(
            f"--sweep {name}: values must be numbers separated by commas, got {values!r}"
        ) from None
    return name, [p.check(v) for v in parsed]


def default_of(cls: type, name: str) -> Any:
    """The default of field ``name`` of request ``cls`` (for a surface that shows it, e.g.
    a UI form's initial value); KeyError for a field without one."""
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise KeyError(f"{cls.__name__}.{name} has no default")


def request_of(cls: type[R], config: Any) -> R:
    """The request ``cls`` made of the same-named fields of ``config`` (a CLI config
    that extends the request with its own options, e.g. ``data`` and ``json``)."""
    names = [f.name for f in dataclasses.fields(cls) if f.init]  # type: ignore[arg-type]
    return cls(**{n: getattr(config, n) for n in names})
