"""``sts-studio eval MODEL``: roll a registered policy out on the twin, store every rollout.

A thin shell over :class:`models.request.EvalRequest` (its fields are the options) and
:func:`models.evaluate.evaluate`: each rollout is the rig's rollout program on a headless
twin rig, recorded as the studio records a live rollout.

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
from models.request import EvalRequest
from sim.configs import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True)
class EvalConfig(EvalRequest):
    """The evaluation request as options, with the data folder and ``--json``."""

    data: Path | None = field(default=None, metadata={"help": "data folder"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})


def run(config: EvalConfig) -> int:
    data_dir = Path(config.data) if config.data else default_data_dir()
    with st.Store.open_in(data_dir) as store:
        try:
            model = store_models.get_model(store, model_id=config.model_id)
        except st.ModelNotFound as exc:
            raise ConfigError(f"{exc} ({store.path})") from None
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
