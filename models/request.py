"""A training request: what to train, as frozen in a job's config or given on the CLI.

The job config (JSON object in the store's jobs table) has the keys of :class:`TrainRequest`:
``dataset`` (name), ``observations`` (list of keys, a comma list or a named set),
``profile`` (name), ``seed``, optional ``max_episodes`` (first N episodes), ``steps``
(override; the lr is then halved at half of it), ``weights_path`` (ImageNet file),
``resume`` (continue the newest checkpoint of the same dataset, observations, profile and
seed, if any: CLI runs), ``resume_from_job``
(continue the checkpoint of an earlier, e.g. cancelled, job with the same dataset,
observations, profile and seed), ``device`` (``auto``: CUDA when available, else CPU).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from models.devices import DEVICES
from models.errors import ModelsError
from models.observations import parse_observation_set, validate_keys
from models.profiles import TrainProfile, get_profile


class RequestError(ModelsError, ValueError):
    """A training request (job config) that cannot be run; the message says what is valid."""


@dataclass(frozen=True)
class TrainRequest:
    dataset: str
    observations: tuple[str, ...]
    profile: str = "cpu-small"
    seed: int = 0
    max_episodes: int | None = None
    steps: int | None = None
    weights_path: str | None = None
    resume: bool = False
    resume_from_job: int | None = None
    device: str = "auto"

    def __post_init__(self) -> None:
        if not isinstance(self.dataset, str) or not self.dataset:
            raise RequestError("dataset: give the name of a dataset in the store")
        obs = self.observations
        keys = parse_observation_set(obs) if isinstance(obs, str) else validate_keys(obs)
        object.__setattr__(self, "observations", keys)
        get_profile(self.profile)
        if self.device.split(":")[0] not in DEVICES:
            raise RequestError(f"device: {self.device!r} is not one of {', '.join(DEVICES)}")
        for name in ("seed", "max_episodes", "steps", "resume_from_job"):
            value = getattr(self, name)
            if value is None and name != "seed":  # seed is required, the others optional
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise RequestError(f"{name}: {value!r} is not a non-negative integer")
        if self.steps == 0 or self.max_episodes == 0:
            raise RequestError("steps and max_episodes must be at least 1 when given")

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
    def from_config(cls, config: dict[str, Any]) -> TrainRequest:
        """Build from a job config; RequestError for unknown or missing keys."""
        if not isinstance(config, dict):
            raise RequestError(
                f"a training job config is a JSON object, got {type(config).__name__}"
            )
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(config) - set(known))
        if unknown:
            raise RequestError(f"unknown training config keys {unknown}; valid: {', '.join(known)}")
        for need in ("dataset", "observations"):
            if need not in config:
                raise RequestError(
                    f"training config lacks {need!r}; valid keys: {', '.join(known)}"
                )
        try:
            return cls(**config)
        except (KeyError, TypeError, ValueError) as exc:
            raise RequestError(str(exc)) from None
