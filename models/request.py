"""The train and evaluate requests: what to train or roll out, with the one set of defaults.

Both are frozen in a job's config (the JSON object in the store's jobs table, checked at
submission by ``POST /jobs``) and are the ``sts-studio train`` / ``eval`` options
(:mod:`models.cli_train`, :mod:`models.cli_eval` add ``--data`` and such). Like the
workflows' requests (:mod:`backend.workflows.requests`), each checks itself and raises
one :class:`RequestError` listing every problem and what would be valid.

:class:`TrainRequest`: ``dataset`` (name), ``observations`` (keys, a comma list or a
named set; default ``all``), ``profile`` (name), ``seed``, optional ``max_episodes``
(first N episodes), ``steps`` (override; the lr is then halved at half of it),
``weights_path`` (ImageNet file), ``resume`` (continue the newest checkpoint of the same
dataset, observations, profile and seed, if any: CLI runs), ``resume_from_job``
(continue the checkpoint of an earlier, e.g. cancelled, job with the same dataset,
observations, profile and seed), ``device`` (``auto``: CUDA when available, else CPU).

:class:`EvalRequest`: ``model_id`` (a registered model), ``task``, ``episodes`` (the
paper's 10), ``test_seed`` (episode i uses seed test_seed + i), ``max_steps`` (optional
cut, for checks), ``physics_seed`` (optional: draw the twin's uncertain physics per
episode, recorded with it).

Light: no torch import, so the studio checks a job config without loading torch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from backend.workflows.requests import MAX_ID, MAX_SEED, Problems, check_task, from_config
from models.devices import DEVICES
from models.errors import ModelsError
from models.observations import ALL_KEYS, OBSERVATION_SETS, parse_observation_set, validate_keys
from models.precision import PRECISIONS
from models.profiles import PROFILES, TrainProfile, get_profile
from sim.configs import ConfigError

MAX_STEPS = 1_000_000  # optimiser steps (the paper profile takes 20k)
MAX_EPISODES = 1000  # rollouts per evaluation
MAX_TRAIN_EPISODES = 10**6  # episodes taken from a dataset


class RequestError(ModelsError, ConfigError):
    """A train or evaluate request (job config, CLI options) that cannot be run; the
    message says what is valid."""


def _observation_keys(p: Problems, obs: Any) -> tuple[str, ...] | None:
    """Canonical keys of a named set, a comma list, or a list of keys (one item may be a
    named set or a comma list: the command line's ``--observations all``)."""
    if isinstance(obs, list | tuple) and len(obs) == 1 and isinstance(obs[0], str):
        obs = obs[0]
    try:
        if isinstance(obs, str):
            return parse_observation_set(obs)
        if isinstance(obs, list | tuple) and all(isinstance(k, str) for k in obs):
            return validate_keys(obs)
    except ModelsError as exc:
        p.add("observations", f"{obs!r}: {exc}")
        return None
    p.add(
        "observations",
        f"{obs!r} is not valid; give a named set ({', '.join(OBSERVATION_SETS)}) or a list "
        f"of keys ({', '.join(ALL_KEYS)})",
    )
    return None


@dataclass(frozen=True)
class TrainRequest:
    dataset: str = field(metadata={"help": "name of a dataset in the store", "positional": True})
    observations: tuple[str, ...] = field(
        default=("all",),
        metadata={
            "help": f"named set ({', '.join(OBSERVATION_SETS)}) or keys (comma-separated "
            f"or one per word) from {', '.join(ALL_KEYS)}"
        },
    )
    profile: str = field(
        default="cpu-small", metadata={"help": f"training profile: {', '.join(PROFILES)}"}
    )
    seed: int = field(default=0, metadata={"help": "seed of the run"})
    max_episodes: int | None = field(
        default=None, metadata={"help": "use only the first N episodes", "flag": "episodes"}
    )
    steps: int | None = field(default=None, metadata={"help": "override the profile's steps"})
    weights_path: str | None = field(
        default=None, metadata={"help": "ImageNet resnet18 .pth file", "flag": "weights"}
    )
    resume: bool = field(default=False, metadata={"help": "continue existing checkpoints"})
    resume_from_job: int | None = field(
        default=None,
        metadata={"help": "continue the checkpoint of this earlier job", "cli": False},
    )
    device: str = field(default="auto", metadata={"help": "auto (CUDA if available), cpu, cuda"})
    precision: str = field(
        default="auto",
        metadata={"help": "auto (bf16/fp16 on CUDA, fp32 on the CPU), fp32, bf16, fp16"},
    )

    def __post_init__(self) -> None:
        p = Problems()
        p.text("dataset", self.dataset)
        keys = _observation_keys(p, self.observations)
        if keys is not None:
            object.__setattr__(self, "observations", keys)
        if self.profile not in PROFILES:
            p.choice("profile", self.profile, PROFILES, "profile")
        p.whole("seed", self.seed, 0, MAX_SEED)
        p.whole("max_episodes", self.max_episodes, 1, MAX_TRAIN_EPISODES, optional=True)
        p.whole("steps", self.steps, 1, MAX_STEPS, optional=True)
        p.whole("resume_from_job", self.resume_from_job, 1, MAX_ID, optional=True)
        if self.weights_path is not None and not Path(self.weights_path).is_file():
            p.add("weights_path", f"no file at {self.weights_path}; give an ImageNet .pth file")
        if not isinstance(self.resume, bool):
            p.add("resume", f"must be true or false, got {self.resume!r}")
        if not isinstance(self.device, str) or self.device.split(":")[0] not in DEVICES:
            p.add("device", f"{self.device!r} is not a device; valid devices: {', '.join(DEVICES)}")
        if self.precision not in PRECISIONS:
            p.choice("precision", self.precision, PRECISIONS, "precision")
        p.raise_if_any(RequestError)

    def training_profile(self) -> TrainProfile:
        """The named profile, with ``steps`` overridden (lr halved halfway) if asked."""
        profile = get_profile(self.profile)
        if self.steps is None:
            return profile
        return profile.with_overrides(
            steps=self.steps,
            lr_halve_at=max(self.steps // 2, 1),
            checkpoint_every=min(profile.checkpoint_every, self.steps),
            log_every=max(1, min(profile.log_every, self.steps // 10 or 1)),
        )

    @property
    def observation_set(self) -> str:
        """The canonical text form stored with a model: keys joined by commas."""
        return ",".join(self.observations)

    def to_config(self) -> dict[str, Any]:
        d = asdict(self)
        d["observations"] = list(self.observations)
        return d

    @classmethod
    def from_config(cls, config: Any) -> TrainRequest:
        """Build from a job config; RequestError for unknown or missing keys."""
        return from_config(cls, config, what="training", error=RequestError)


@dataclass(frozen=True)
class EvalRequest:
    model_id: int = field(
        metadata={"help": "id of a trained model in the store", "positional": True, "flag": "model"}
    )
    task: str = field(default="FlatHandleOpen", metadata={"help": "the task to roll out"})
    episodes: int = field(default=10, metadata={"help": "test episodes"})
    test_seed: int = field(default=1000, metadata={"help": "seed of the first test episode"})
    max_steps: int | None = field(default=None, metadata={"help": "cut episodes short (checks)"})
    physics_seed: int | None = field(
        default=None,
        metadata={
            "help": "draw the twin's uncertain physics (sim.physics_domain) per episode from "
            "this seed, recorded with each episode (default: nominal physics)"
        },
    )

    def __post_init__(self) -> None:
        p = Problems()
        p.whole("model_id", self.model_id, 1, MAX_ID)
        check_task(p, self.task)
        p.whole("episodes", self.episodes, 1, MAX_EPISODES)
        p.whole("test_seed", self.test_seed, 0, MAX_SEED)
        p.whole("max_steps", self.max_steps, 1, optional=True)
        p.whole("physics_seed", self.physics_seed, 0, MAX_SEED, optional=True)
        p.raise_if_any(RequestError)

    @classmethod
    def from_config(cls, config: Any) -> EvalRequest:
        return from_config(cls, config, what="evaluation", error=RequestError)
