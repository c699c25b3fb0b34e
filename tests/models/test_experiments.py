"""The experiment grid: the smoke preset from spec to report through the local job pool
and through a real (local) Ray, resumed, with a failing cell, and bad specs refused."""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
import pytest

from backend import store as st
from backend.store import jobs as store_jobs
from models.experiments.data import dataset_name
from models.experiments.run import cell_jobs, run_experiment
from models.experiments.spec import ExperimentSpec, preset
from models.request import RequestError
from studio.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return tmp_path_factory.mktemp("experiments") / "data"


def _last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def test_smoke_runs_to_a_report_locally_and_a_rerun_skips_every_cell(data, capsys):
    args = ["experiment", "run", "--preset", "smoke", "--data", str(data), "--json"]
    assert main(args) == 0
    report = _last_json(capsys.readouterr().out)
    assert report["experiment"] == "smoke" and report["ran"] == 2 and report["skipped"] == 0
    cells = report["cells"]
    assert [c["variant"] for c in cells] == ["fm", "nofm"]
    assert all(c["status"] == "succeeded" and c["episodes"] == 2 for c in cells)
    assert all(0.0 <= c["success_rate"] <= 1.0 and c["model_id"] for c in cells)
    fm = report["effects"]["fm"]
    assert fm["pairs"] == 1
    assert fm["mean"] == pytest.approx(cells[0]["success_rate"] - cells[1]["success_rate"])
    png = cv2.imread(report["figures"]["success"])
    assert png is not None and png.shape[0] > 200
    with st.Store.open_in(data) as s:
        # every cell is a job with its rollouts in Review, and the run is a job too
        for c in cells:
            job = store_jobs.get_job(s, job_id=c["job_id"])
            assert job.kind == "experiment-cell" and job.progress == 1.0
            for row in job.result["rollouts"]:
                ep = st.get_episode(s, episode_id=row["episode_id"])
                assert ep.kind == "rollout" and ep.policy_id == c["model_id"]
        exp = store_jobs.get_job(s, job_id=report["job_id"])
        assert exp.kind == "experiment" and exp.status == "succeeded" and exp.progress == 1.0
        # the no-FM dataset keeps its failed replays, and says so
        spec = preset("smoke")
        ds = st.get_dataset(s, name=dataset_name(spec, "GlassKnobOpen", "nofm", "switch"))
        ids = st.resolve_dataset(s, name=ds.name)
        replays = st.list_episodes(s, kind="replay", status="complete").items
        nofm = [e for e in replays if not (e.settings or {}).get("force_matching", True)]
        assert sorted(ids) == sorted(e.id for e in nofm)  # every complete plain replay
        failed = [e for e in nofm if e.outcome == "failure"]
        assert "keeps all complete replays" in ds.description
        assert f"{len(failed)} failed" in ds.description
    # the report command shows the same, and a rerun runs nothing
    assert main(["experiment", "report", "smoke", "--data", str(data), "--json"]) == 0
    again = _last_json(capsys.readouterr().out)
    assert [c["success_rate"] for c in again["cells"]] == [c["success_rate"] for c in cells]
    assert main(args) == 0
    rerun = _last_json(capsys.readouterr().out)
    assert rerun["ran"] == 0 and rerun["skipped"] == 2
    assert [c["job_id"] for c in rerun["cells"]] == [c["job_id"] for c in cells]


def test_a_rerun_with_other_sts_optics_is_refused(data, monkeypatch):
    """The data and cells of an experiment are for one twin: a rerun under the other
    optics preset would silently reuse them, so it is refused and names the way out."""
    monkeypatch.setenv("STS_STUDIO_STS_OPTICS", "narrow")  # the data was made with real-matched
    with (
        st.Store.open_in(data) as s,
        pytest.raises(RequestError, match="give the run another name"),
    ):
        run_experiment(s, data, preset("smoke"), say=lambda _m: None)


def test_the_ray_executor_runs_cells_for_real(data):
    """A local Ray (small object store, no dashboard) runs two new seeds of the smoke
    experiment on the data the local run made."""
    spec = dataclasses.replace(preset("smoke"), seeds=(1, 2))
    with st.Store.open_in(data) as s:
        report = run_experiment(s, data, spec, executor="ray", say=lambda _m: None)
        assert report["ran"] == 4 and report["succeeded"] == 4
        jobs = cell_jobs(s, "smoke")
        ray_cells = [j for j in jobs.values() if j.config["cell"]["seed"] in (1, 2)]
        assert len(ray_cells) == 4 and all(j.status == "succeeded" for j in ray_cells)
        assert all(j.result["episodes"] == 2 for j in ray_cells)
        groups = {g["variant"]: g for g in report["groups"]}
        assert groups["fm"]["seeds"] == 2 and groups["fm"]["ci95"] is not None


def test_cancelling_the_experiment_job_cancels_its_cells(data):
    """A cancel through the job system (the flag ``POST /jobs/{id}/cancel`` sets) stops
    the run: the running cell stops at its next check, the queued ones never start."""
    import threading
    import time

    spec = dataclasses.replace(preset("smoke"), seeds=(3, 4, 5))
    out: dict = {}

    def run() -> None:
        with st.Store.open_in(data, recover=False) as s:
            out["report"] = run_experiment(s, data, spec, workers=1, say=lambda _m: None)

    thread = threading.Thread(target=run)
    thread.start()
    with st.Store.open_in(data, recover=False) as s:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            cells = [j for j in cell_jobs(s, "smoke").values() if j.config["cell"]["seed"] >= 3]
            if any(j.status == "running" for j in cells):
                break
            time.sleep(0.2)
        (exp,) = [
            j for j in store_jobs.list_jobs(s, kind="experiment").items if j.status == "running"
        ]
        store_jobs.request_cancel(s, job_id=exp.id)
        thread.join(120)
        assert not thread.is_alive()
        assert store_jobs.get_job(s, job_id=exp.id).status == "cancelled"
        cells = [j for j in cell_jobs(s, "smoke").values() if j.config["cell"]["seed"] >= 3]
        assert len(cells) == 6 and all(j.status in ("cancelled", "succeeded") for j in cells)
        assert sum(j.status == "cancelled" for j in cells) >= 4


def test_a_failing_cell_is_reported_and_the_others_finish(data, capsys):
    spec = dataclasses.replace(preset("smoke"), name="smoke-fail")
    from models.experiments.data import prepare

    with st.Store.open_in(data) as s:
        prepare(s, spec, say=lambda _m: None)
        # the plain replays are discarded in Review: that cell has nothing to train on
        for i in st.resolve_dataset(s, name=dataset_name(spec, "GlassKnobOpen", "nofm", "switch")):
            st.delete_episode(s, episode_id=i, reason="test: discarded")
        report = run_experiment(s, data, spec, say=lambda _m: None)
    by = {c["variant"]: c for c in report["cells"]}
    assert by["fm"]["status"] == "succeeded"
    assert by["nofm"]["status"] == "failed" and "training failed" in by["nofm"]["error"]
    assert report["failed"] == 1 and report["effects"]["fm"] is None
    with st.Store.open_in(data) as s:
        again = run_experiment(s, data, spec, say=lambda _m: None)
        assert again["ran"] == 0  # a failed cell waits for --retry-failed
        retried = run_experiment(s, data, spec, retry_failed=True, say=lambda _m: None)
        assert retried["ran"] == 1 and retried["failed"] == 1
    assert main(["experiment", "report", "smoke-fail", "--data", str(data)]) == 0
    assert "FAILED GlassKnobOpen/nofm" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"tasks": ["Fly"]}, "valid tasks: FlatHandleOpen"),
        ({"observations": ["eyes"]}, "valid observation sets: all"),
        ({"modes": ["psychic"]}, "valid modes: switch, tactile, visual"),
        ({"variants": ["fm", "half"]}, "valid variants: fm, nofm"),
        ({"demos": [10], "test_seed": 5}, "overlap the demo seeds 0..19"),
        ({"seeds": []}, "must be a non-empty list"),
        ({"name": "a b"}, "is not valid"),
        ({"colour": "red"}, "unknown fields ['colour']"),
    ],
)
def test_bad_specs_are_refused_with_the_valid_choices(fields, message):
    with pytest.raises(RequestError, match=message.replace("[", r"\[").replace("]", r"\]")):
        ExperimentSpec.from_dict({"name": "x", **fields})


def test_the_cli_refuses_bad_input_naming_what_is_valid(tmp_path, capsys):
    spec = tmp_path / "exp.toml"
    spec.write_text('name = "t"\ntasks = ["FlatHandleOpen", "Fly"]\n')
    for args, message in [
        (["--preset", "paper-everything"], "valid presets: paper-fm, paper-modalities"),
        ([str(spec)], "valid tasks: FlatHandleOpen"),
        (["--preset", "smoke", "--executor", "slurm"], "invalid choice: 'slurm'"),
        ([], "give a spec file or --preset NAME"),
        ([str(tmp_path / "none.toml")], "no file at"),
    ]:
        with pytest.raises(SystemExit) as info:
            main(["experiment", "run", *args, "--data", str(tmp_path / "d")])
        assert info.value.code == 2
        assert message in capsys.readouterr().err, args
    with pytest.raises(SystemExit):
        main(["experiment", "report", "nothing", "--data", str(tmp_path / "d")])
    assert "no experiment 'nothing'" in capsys.readouterr().err


def test_a_dry_run_plans_without_running(tmp_path, capsys):
    assert (
        main(
            [
                "experiment",
                "run",
                "--preset",
                "cpu-fm-sts",
                "--dry-run",
                "--json",
                "--data",
                str(tmp_path / "d"),
            ]
        )
        == 0
    )
    plan = _last_json(capsys.readouterr().out)
    # 2 tasks x FM/no-FM x 2 observation sets x 3 seeds
    assert len(plan["run"]) == 24 and not plan["done"]
    assert np.all(["GlassKnobOpen/" in k or "FlatHandleOpen/" in k for k in plan["run"]])
