"""``POST /jobs`` checks a config at submission: an unknown dataset, profile or
observation set is a 422 that lists the valid ones, and no job row or process appears."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from api_helpers import Served, record, served

from studio.job_checks import JOB_LAUNCHERS


@pytest.fixture(scope="module")
def s(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    with served(tmp_path_factory.mktemp("jobs"), speed=5.0, job_launchers=JOB_LAUNCHERS) as srv:
        srv.http.post("/rig/lease", headers=srv.as_client("op"))
        ep = record(srv, "op")
        r = srv.http.post("/datasets", json={"name": "demos", "episode_ids": [ep["id"]]})
        assert r.status_code in (200, 201), r.text
        yield srv


def _post(s: Served, config: dict) -> tuple[int, str]:
    r = s.http.post("/jobs", json={"kind": "train", "config": config})
    return r.status_code, r.json()["detail"] if r.status_code != 201 else ""


def test_unknown_dataset_profile_and_observations_are_422_listing_the_valid_ones(s: Served):
    code, detail = _post(
        s, {"dataset": "nope", "observations": "everything", "profile": "huge", "seed": 0}
    )
    assert code == 422
    for valid in ("demos", "cpu-small", "paper", "all", "wrist_rgb", "rel_pose"):
        assert valid in detail, (valid, detail)
    assert "'nope'" in detail and "'huge'" in detail and "everything" in detail
    code, detail = _post(s, {"dataset": "demos", "observations": ["wrist_rgb", "smell"]})
    assert code == 422 and "'smell'" in detail and "sts_rgb" in detail
    # observations default to "all" (as on the command line); an empty set is refused
    code, detail = _post(s, {"dataset": "demos", "observations": []})
    assert code == 422 and "at least one key" in detail and "sts_rgb" in detail
    for steps in (2.5, -1, 0, 10**9, "abc", True):
        code, detail = _post(s, {"dataset": "demos", "observations": "all", "steps": steps})
        assert code == 422 and "steps" in detail and "1 to 1000000" in detail, steps
    assert s.http.get("/jobs").json()["total"] == 0  # nothing was created


def test_an_experiment_job_is_checked_and_its_preset_expanded(s: Served):
    def post(config: dict) -> tuple[int, str]:
        r = s.http.post("/jobs", json={"kind": "experiment", "config": config})
        return r.status_code, r.json()["detail"] if r.status_code != 201 else ""

    before = s.http.get("/jobs").json()["total"]
    code, detail = post({"preset": "paper-everything"})
    assert code == 422 and "valid presets: paper-fm, paper-modalities" in detail
    code, detail = post({"preset": "smoke", "executor": "slurm", "workers": 0})
    assert code == 422 and "valid executors: local, ray" in detail and "1 to 256" in detail
    code, detail = post({"spec": {"name": "x", "tasks": ["Fly"], "demos": [5], "test_seed": 3}})
    assert code == 422 and "valid tasks: FlatHandleOpen" in detail
    code, detail = post({"spec": {"name": "x"}, "preset": "smoke"})
    assert code == 422 and "either spec" in detail
    code, detail = post({"preset": "smoke", "colour": "red"})
    assert code == 422 and "unknown key 'colour'" in detail
    # an experiment's cells are started by the experiment, not one by one
    r = s.http.post("/jobs", json={"kind": "experiment-cell", "config": {}})
    assert r.status_code == 422 and "experiment" in r.json()["detail"]
    assert s.http.get("/jobs").json()["total"] == before  # nothing was created
