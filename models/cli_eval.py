"""``sts-studio eval MODEL``: roll a registered policy out on the twin, store every rollout.

The paper's protocol is 10 test episodes per trained seed at a fixed test seed: episode i
uses seed ``test_seed + i``, so every policy meets the same start poses. A rollout the twin
failed (not the policy) is listed as ``twin`` and counted apart; ``--json`` prints the
summary as one JSON object on the last line.
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

from backend import store as st
from backend.datadir import default_data_dir
from backend.store import models as store_models
from models.errors import ModelsError
from models.evaluate import evaluate
from models.policy import Policy
from sim.configs import ConfigError
from sim.tasks import TASKS

log = logging.getLogger(__name__)


@dataclass
class EvalConfig:
    model: int = field(metadata={"help": "id of a trained model in the store", "positional": True})
    task: str = field(default="FlatHandleOpen", metadata={"help": f"one of {', '.join(TASKS)}"})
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
    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ConfigError(f"unknown task {self.task!r}; valid tasks: {', '.join(TASKS)}")
        if self.episodes < 1:
            raise ConfigError(f"--episodes must be at least 1, got {self.episodes}")
        if self.max_steps is not None and self.max_steps < 1:
            raise ConfigError(f"--max-steps must be at least 1, got {self.max_steps}")


def run(config: EvalConfig) -> int:
    data_dir = Path(config.data) if config.data else default_data_dir()
    with st.Store.open_in(data_dir) as store:
        try:
            model = store_models.get_model(store, model_id=config.model)
        except st.NotFound:
            known = [m.id for m in store_models.list_models(store)]
            raise ConfigError(
                f"no model {config.model} in {store.path}; known model ids: {known or '(none yet)'}"
            ) from None
        try:
            policy = Policy.from_checkpoint(Path(model.checkpoint_path))
        except ModelsError as exc:
            raise ConfigError(str(exc)) from None
        seeds = [config.test_seed + i for i in range(config.episodes)]
        summary = evaluate(
            policy,
            config.task,
            seeds,
            store,
            model.id,
            config.max_steps,
            physics_seed=config.physics_seed,
        )
    print(
        f"model {model.id} ({model.dataset}, {model.observation_set}, {model.profile}, "
        f"seed {model.seed}) on {config.task}"
    )
    print(f"{'seed':>6}  {'result':<8}  {'steps':>5}  {'episode':>7}  reason")
    for r in summary.rollouts:
        result = "success" if r.success else "twin" if r.twin_failure else "failure"
        print(f"{r.seed:>6}  {result:<8}  {r.steps:>5}  {r.episode_id!s:>7}  {r.reason}")
    print(
        f"success rate {summary.success_rate:.0%} ({len(summary.rollouts)} episodes; "
        f"{summary.policy_failures} policy failures, {summary.twin_failures} twin failures)"
    )
    if config.json:
        print(
            json.dumps(
                {
                    "model_id": model.id,
                    "task": config.task,
                    "success_rate": summary.success_rate,
                    "policy_failures": summary.policy_failures,
                    "twin_failures": summary.twin_failures,
                    "rollouts": [asdict(r) for r in summary.rollouts],
                }
            )
        )
    return 0
