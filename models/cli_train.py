"""``sts-studio train DATASET``: train policies on a store dataset, one per seed, in-process.

Each seed's run is registered in the store's models table and its checkpoint written under
``<data>/models/...`` (see :mod:`models.run_training`). For training from the browser the
studio starts :mod:`models.train_job` instead; both do the same work. Ctrl-C stops at the
next step phase and saves a checkpoint that ``--resume`` continues.
"""

from __future__ import annotations

import logging
import signal
from dataclasses import dataclass, field
from pathlib import Path

from backend import store as st
from backend.datadir import default_data_dir
from models.devices import DEVICES
from models.errors import ModelsError, TrainingCancelled
from models.observations import ALL_KEYS, OBSERVATION_SETS, parse_observation_set
from models.profiles import PROFILES
from models.request import TrainRequest
from models.run_training import train_from_store
from models.trainer import Progress
from sim.configs import ConfigError

log = logging.getLogger(__name__)


@dataclass
class TrainConfig:
    dataset: str = field(metadata={"help": "name of a dataset in the store", "positional": True})
    observations: str = field(
        default="all",
        metadata={
            "help": f"named set ({', '.join(OBSERVATION_SETS)}) or comma-separated keys "
            f"from {', '.join(ALL_KEYS)}"
        },
    )
    profile: str = field(
        default="cpu-small", metadata={"help": f"training profile: {', '.join(PROFILES)}"}
    )
    seeds: tuple[int, ...] = field(default=(0,), metadata={"help": "one run per seed"})
    episodes: int | None = field(default=None, metadata={"help": "use only the first N episodes"})
    steps: int | None = field(default=None, metadata={"help": "override the profile's steps"})
    weights: Path | None = field(default=None, metadata={"help": "ImageNet resnet18 .pth file"})
    resume: bool = field(default=False, metadata={"help": "continue existing checkpoints"})
    device: str = field(default="auto", metadata={"help": "auto (CUDA if available), cpu, cuda"})
    data: Path | None = field(default=None, metadata={"help": "data folder"})

    def __post_init__(self) -> None:
        try:
            keys = parse_observation_set(self.observations)
        except ModelsError as exc:
            raise ConfigError(str(exc)) from None
        if self.profile not in PROFILES:
            raise ConfigError(f"unknown profile {self.profile!r}; valid: {', '.join(PROFILES)}")
        if not self.seeds or any(s < 0 for s in self.seeds):
            raise ConfigError("--seeds: give one or more non-negative integers")
        for name in ("episodes", "steps"):
            value = getattr(self, name)
            if value is not None and value < 1:
                raise ConfigError(f"--{name} must be at least 1, got {value}")
        if self.weights is not None and not Path(self.weights).is_file():
            raise ConfigError(f"--weights: no file at {self.weights}")
        if self.device.split(":")[0] not in DEVICES:
            raise ConfigError(f"--device {self.device!r}; valid: {', '.join(DEVICES)}")
        self.keys = keys

    def requests(self) -> list[TrainRequest]:
        return [
            TrainRequest(
                dataset=self.dataset,
                observations=self.keys,
                profile=self.profile,
                seed=seed,
                max_episodes=self.episodes,
                steps=self.steps,
                weights_path=str(self.weights) if self.weights else None,
                resume=self.resume,
                device=self.device,
            )
            for seed in self.seeds
        ]


def _progress(p: Progress) -> None:
    log.info(
        "step %d/%d loss %.5g lr %.3g (%.0f samples/s)",
        p.step,
        p.steps,
        p.loss,
        p.lr,
        p.samples_per_s,
    )


def run(config: TrainConfig) -> int:
    data_dir = Path(config.data) if config.data else default_data_dir()
    interrupted: list[int] = []

    def on_sigint(signum: int, _frame: object) -> None:
        interrupted.append(signum)  # stop at the next step phase and save a checkpoint

    rows = []
    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        with st.Store.open_in(data_dir) as store:
            for request in config.requests():
                try:
                    outcome = train_from_store(
                        store,
                        data_dir,
                        request,
                        progress=_progress,
                        should_stop=lambda: bool(interrupted),
                    )
                except TrainingCancelled as exc:
                    print(f"seed {request.seed}: {exc}; rerun with --resume to continue")
                    return 130
                except ModelsError as exc:
                    raise ConfigError(str(exc)) from None
                r = outcome.result
                rows.append((request.seed, outcome.model.id, r.step, r.final_loss, r.checkpoint))
    finally:
        signal.signal(signal.SIGINT, previous)
    print(f"{'seed':>4}  {'model':>5}  {'steps':>6}  {'final loss':>10}  checkpoint")
    for seed, model_id, steps, loss, path in rows:
        print(f"{seed:>4}  {model_id:>5}  {steps:>6}  {loss:>10.4g}  {path}")
    return 0
