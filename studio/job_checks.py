"""Job configs checked at submission, before a job row or a process exists.

The backend starts job modules by name and never imports ``models``; so the checks
that need the models package's vocabulary (observation sets and keys, training
profiles) live here, at the studio layer that assembles the app, and wrap the
backend's launchers: ``POST /jobs`` and the UI's Train and Evaluate tabs get a 422
(:class:`backend.store.InvalidValue`) that lists every problem and the valid choices
(datasets in the store, observation sets and keys, profiles, tasks), instead of a job
that fails later with "training config lacks 'observations'".
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from backend import store as st
from backend.jobs.launchers import JOB_LAUNCHERS as BACKEND_LAUNCHERS

MAX_SEED = 2**31 - 1
MAX_STEPS = 1_000_000  # optimiser steps (the paper profile takes 20k)
MAX_EPISODES = 1000  # rollouts per evaluation job

Check = Callable[[st.Store, Mapping[str, Any]], list[str]]


def _vocabulary() -> tuple[dict[str, tuple[str, ...]], tuple[str, ...], tuple[str, ...]]:
    """Observation sets, observation keys and training profiles (no torch import)."""
    from models.observations import ALL_KEYS, OBSERVATION_SETS
    from models.profiles import PROFILES

    return dict(OBSERVATION_SETS), tuple(ALL_KEYS), tuple(PROFILES)


def _integer(config: Mapping[str, Any], key: str, lo: int, hi: int, *, required: bool) -> list[str]:
    if key not in config or config[key] is None:
        return [f"{key}: missing; give a whole number {lo} to {hi}"] if required else []
    value = config[key]
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        return [f"{key}: {value!r} is not valid; give a whole number {lo} to {hi}"]
    return []


def check_train(store: st.Store, config: Mapping[str, Any]) -> list[str]:
    """Problems with a training config (empty when it is fine)."""
    sets, keys, profiles = _vocabulary()
    problems = []
    datasets = [d.name for d in st.list_datasets(store)]
    name = config.get("dataset")
    if name not in datasets:
        have = ", ".join(datasets) or "none yet (save one from Review's search)"
        problems.append(f"dataset: {name!r} is not in the store; valid datasets: {have}")
    obs = config.get("observations")
    valid_obs = f"a named set ({', '.join(sets)}) or a list of keys ({', '.join(keys)})"
    if obs is None:
        problems.append(f"observations: missing; give {valid_obs}")
    else:
        given = obs.split(",") if isinstance(obs, str) and obs not in sets else obs
        if isinstance(given, str):
            given = [given]
        if not isinstance(given, list | tuple) or not given:
            problems.append(f"observations: {obs!r} is not valid; give {valid_obs}")
        else:
            unknown = [k for k in given if not isinstance(k, str) or k.strip() not in keys]
            if unknown and not (isinstance(obs, str) and obs in sets):
                problems.append(f"observations: unknown {unknown}; give {valid_obs}")
    profile = config.get("profile", "cpu-small")
    if profile not in profiles:
        problems.append(f"profile: {profile!r} is not known; valid profiles: {', '.join(profiles)}")
    problems += _integer(config, "seed", 0, MAX_SEED, required=False)
    problems += _integer(config, "steps", 1, MAX_STEPS, required=False)
    problems += _integer(config, "max_episodes", 1, 10**6, required=False)
    return problems


def check_evaluate(store: st.Store, config: Mapping[str, Any]) -> list[str]:
    """Problems with an evaluation config (empty when it is fine)."""
    from sim.tasks import TASKS

    problems = []
    model_id = config.get("model_id")
    if isinstance(model_id, bool) or not isinstance(model_id, int):
        problems.append(f"model_id: {model_id!r} is not a model id (see GET /models)")
    else:
        try:
            st.get_model(store, model_id=model_id)
        except st.NotFound:
            problems.append(f"model_id: no model {model_id} in the store (see GET /models)")
    task = config.get("task")
    if task is not None and task not in TASKS:
        problems.append(f"task: {task!r} is not known; valid tasks: {', '.join(TASKS)}")
    problems += _integer(config, "episodes", 1, MAX_EPISODES, required=False)
    problems += _integer(config, "test_seed", 0, MAX_SEED, required=False)
    return problems


CHECKS: dict[str, Check] = {"train": check_train, "evaluate": check_evaluate}


def checked(kind: str, launch: Callable[..., st.Job], check: Check) -> Callable[..., st.Job]:
    """``launch`` behind ``check``: InvalidValue (422) listing every problem, or launch."""

    def launch_checked(store: st.Store, config: Mapping[str, Any]) -> st.Job:
        if not isinstance(config, Mapping):
            raise st.InvalidValue("config", f"a {kind} job's config must be a JSON object")
        problems = check(store, config)
        if problems:
            raise st.InvalidValue("config", f"{kind} job refused: " + "; ".join(problems))
        return launch(store, config)

    launch_checked.__name__ = f"launch_{kind}_checked"
    return launch_checked


JOB_LAUNCHERS = {
    kind: checked(kind, launch, CHECKS[kind]) if kind in CHECKS else launch
    for kind, launch in BACKEND_LAUNCHERS.items()
}
