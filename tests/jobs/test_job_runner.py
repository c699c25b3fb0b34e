"""The local job runner: real subprocesses in their own process group, through the store."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from backend import store as st
from backend.jobs import runner
from backend.jobs.launchers import JOB_LAUNCHERS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "models"))
from models_store_helpers import make_dataset, record_episodes

from models.synthetic import make_episodes


@pytest.fixture
def store(tmp_path):
    s = st.Store.open_in(tmp_path / "data", wrist_format="png")
    ids = record_episodes(s, make_episodes(n_episodes=2, steps=6, width=32, height=24))
    make_dataset(s, "demos", ids)
    yield s
    s.close()


def _config(**kw):
    return {
        "dataset": "demos",
        "observations": ["wrist_rgb", "sts_rgb", "rel_pose"],
        "profile": "cpu-small",
        "seed": 1,
        "steps": 3,
        **kw,
    }


def _wait(store, job_id, statuses, timeout=120.0):
    end = time.monotonic() + timeout
    while (job := st.get_job(store, job_id=job_id)).status not in statuses:
        assert time.monotonic() < end, job
        time.sleep(0.1)
    return job


def test_a_launched_training_job_runs_in_its_own_process_and_registers_a_model(store):
    job = JOB_LAUNCHERS["train"](store, _config())
    assert job.pid and Path(job.log_path).parent.name == "jobs"
    done = _wait(store, job.id, ("succeeded", "failed", "cancelled"))
    assert done.status == "succeeded", done.message
    assert st.list_models(store, job_id=job.id)


def test_cancel_stops_a_running_job_within_five_seconds_and_says_so(store):
    job = runner.launch(store, "train", _config(steps=1_000_000))
    _wait(store, job.id, ("running",))
    _wait_progress = time.monotonic() + 60
    while st.get_job(store, job_id=job.id).progress <= 0 and time.monotonic() < _wait_progress:
        time.sleep(0.1)
    t0 = time.monotonic()
    runner.cancel(store, job.id)
    done = _wait(store, job.id, ("cancelled", "failed", "succeeded"), timeout=30)
    assert done.status == "cancelled" and time.monotonic() - t0 < 5.0
    assert "cancel" in (done.message or "").lower()


def test_a_bad_config_fails_the_job_with_the_reason(store):
    job = runner.launch(store, "train", _config(profile="huge"))
    done = _wait(store, job.id, ("succeeded", "failed", "cancelled"))
    assert done.status == "failed" and "valid profiles" in done.message


def test_unknown_kind_lists_the_valid_ones(store):
    with pytest.raises(
        st.InvalidValue,
        match="valid kinds: evaluate, experiment, experiment-cell, export, import, train, variants",
    ):
        runner.launch(store, "dance", {})
