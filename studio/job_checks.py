"""Job configs checked at submission, before a job row or a process exists.

The backend starts job modules by name and never imports ``models``; so the checks
live here, at the studio layer that assembles the app, and wrap the backend's
launchers. A config is checked by building the job's own request
(:class:`models.request.TrainRequest`, :class:`models.request.EvalRequest`,
:class:`backend.workflows.requests.VariantsRequest`: the same checks and defaults as
the job and the CLI) plus what only the store knows (the dataset, the model):
``POST /jobs`` and the UI's Train and Evaluate tabs get a 422
(:class:`backend.store.InvalidValue`) that lists every problem and the valid choices,
instead of a job that fails later.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from backend import store as st
from backend.jobs.launchers import JOB_LAUNCHERS as BACKEND_LAUNCHERS

Check = Callable[[st.Store, Mapping[str, Any]], list[str]]


def _request_problems(build: Callable[[Any], Any], config: Mapping[str, Any]) -> list[str]:
    """The problems the request finds with ``config`` (its own checks, every one)."""
    from sim.configs import ConfigError

    try:
        build(dict(config))
    except ConfigError as exc:
        return [f"{f} {p}" for f, p in exc.problems] if exc.problems else [str(exc)]
    return []


def _dataset_problems(store: st.Store, name: Any) -> list[str]:
    datasets = [d.name for d in st.list_datasets(store)]
    if name in datasets:
        return []
    have = ", ".join(datasets) or "none yet (save one from Review's search)"
    return [f"dataset {name!r} is not in the store; valid datasets: {have}"]


def check_train(store: st.Store, config: Mapping[str, Any]) -> list[str]:
    """Problems with a training config (empty when it is fine)."""
    from models.request import TrainRequest

    problems = _dataset_problems(store, config.get("dataset"))
    return problems + [
        p
        for p in _request_problems(TrainRequest.from_config, config)
        if not (problems and p.startswith("dataset "))  # said once, with the valid ones
    ]


def check_evaluate(store: st.Store, config: Mapping[str, Any]) -> list[str]:
    """Problems with an evaluation config (empty when it is fine)."""
    from models.request import EvalRequest

    problems = _request_problems(EvalRequest.from_config, config)
    model_id = config.get("model_id")
    if isinstance(model_id, int) and not isinstance(model_id, bool) and not problems:
        try:
            st.get_model(store, model_id=model_id)
        except st.ModelNotFound as exc:
            problems.append(f"model_id: {exc}")
    return problems


def check_variants(store: st.Store, config: Mapping[str, Any]) -> list[str]:
    """Problems with a dataset-variants config (empty when it is fine)."""
    from backend.workflows.requests import VariantsRequest

    problems = _dataset_problems(store, config.get("dataset"))
    return problems + [
        p
        for p in _request_problems(VariantsRequest.from_config, config)
        if not (problems and p.startswith("dataset "))
    ]


def experiment_config(
    store: st.Store, config: Mapping[str, Any]
) -> tuple[dict[str, Any], list[str]]:
    """An experiment job's config with ``preset`` expanded into its ``spec``, and the
    problems with it (``spec`` or ``preset``; ``executor``, ``workers``)."""
    from models.experiments.executors import EXECUTORS
    from models.experiments.spec import ExperimentSpec, preset
    from sim.configs import ConfigError

    # sts_optics is recorded here (the studio's, which the job inherits); a client's is replaced
    known = {
        "spec",
        "preset",
        "name",
        "executor",
        "workers",
        "address",
        "retry_failed",
        "sts_optics",
    }
    problems = [
        f"unknown key {k!r}; valid keys: {', '.join(sorted(known))}"
        for k in config
        if k not in known
    ]
    spec = None
    try:
        if ("spec" in config) == ("preset" in config):
            problems.append("give either spec (the fields of a spec) or preset (a name)")
        elif "preset" in config:
            overrides = {"name": config["name"]} if config.get("name") else {}
            spec = preset(config["preset"], **overrides)
        else:
            spec = ExperimentSpec.from_dict(config["spec"])
    except ConfigError as exc:
        problems += [f"{f} {p}" for f, p in exc.problems] if exc.problems else [str(exc)]
    executor = config.get("executor", "local")
    if executor not in EXECUTORS:
        problems.append(
            f"executor {executor!r} is not valid; valid executors: {', '.join(EXECUTORS)}"
        )
    workers = config.get("workers")
    if workers is not None and (
        not isinstance(workers, int) or isinstance(workers, bool) or not 1 <= workers <= 256
    ):
        problems.append(f"workers {workers!r} is not valid; give 1 to 256")
    out: dict[str, Any] = {
        "spec": spec.to_dict() if spec is not None else None,
        "executor": executor,
        "workers": workers,
        "address": config.get("address"),
        "retry_failed": bool(config.get("retry_failed", False)),
    }
    if spec is not None:
        from models.experiments.run import check_same_twin, twin_optics

        out["sts_optics"] = twin_optics()  # what the job's twins will use (its environment)
        try:
            check_same_twin(store, spec.name)
        except ConfigError as exc:
            problems += [f"{f} {p}" for f, p in exc.problems] if exc.problems else [str(exc)]
    return out, problems


def _launch_experiment(launch: Callable[..., st.Job]) -> Callable[..., st.Job]:
    def launch_experiment(store: st.Store, config: Mapping[str, Any]) -> st.Job:
        if not isinstance(config, Mapping):
            raise st.InvalidValue("config", "an experiment job's config must be a JSON object")
        expanded, problems = experiment_config(store, config)
        if problems:
            raise st.InvalidValue("config", "experiment job refused: " + "; ".join(problems))
        return launch(store, expanded)

    return launch_experiment


CHECKS: dict[str, Check] = {
    "train": check_train,
    "evaluate": check_evaluate,
    "variants": check_variants,
}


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
JOB_LAUNCHERS["experiment"] = _launch_experiment(BACKEND_LAUNCHERS["experiment"])
