"""``sts-studio train DATASET``: train policies on a store dataset, one per seed, in-process.

A thin shell over :class:`models.request.TrainRequest` (its fields are the options)
and :func:`models.run_training.train_from_store`.

Each seed's run is registered in the store's models table and its checkpoint written under
``<data>/models/...`` (see :mod:`models.run_training`). For training from the browser the
studio starts :mod:`models.train_job` instead; both do the same work. Ctrl-C stops at the
next step phase and saves a checkpoint that ``--resume`` continues.
"""

from __future__ import annotations

import logging
import signal
from dataclasses import dataclass, field, replace
from pathlib import Path

from backend import store as st
from backend.datadir import default_data_dir
from backend.workflows.requests import MAX_SEED, Problems, default_of, request_of
from models.errors import ModelsError, TrainingCancelled
from models.request import RequestError, TrainRequest
from models.run_training import train_from_store
from models.trainer import Progress
from sim.configs import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainConfig(TrainRequest):
    """The training request as options, with one run per seed of ``--seeds`` (its
    ``seed`` is not an option) and the data folder."""

    seed: int = field(default=0, init=False, metadata={"cli": False})
    seeds: tuple[int, ...] = field(
        default=(default_of(TrainRequest, "seed"),),
        metadata={"help": "one run per seed"},
    )
    data: Path | None = field(default=None, metadata={"help": "data folder"})

    def __post_init__(self) -> None:
        p = Problems()
        if not self.seeds:
            p.add("seeds", "give one or more seeds")
        for seed in self.seeds:
            p.whole("seeds", seed, 0, MAX_SEED)
        try:
            super().__post_init__()
        except RequestError as exc:  # one error with every problem
            p.items += exc.problems
        p.raise_if_any(RequestError)

    def requests(self) -> list[TrainRequest]:
        base = request_of(TrainRequest, self)
        return [replace(base, seed=seed) for seed in self.seeds]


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
