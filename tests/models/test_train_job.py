"""Training as a store job: success and registration, cancellation, bad configs, resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from models_store_helpers import make_dataset, record_episodes

from backend import store as st
from backend.store import jobs, models
from models.policy import Policy
from models.synthetic import make_episodes
from models.train_job import EXIT_CANCELLED, EXIT_CONFIG, EXIT_OK, run_job

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def data_dir(tmp_path):
    d = tmp_path / "data"
    with st.Store.open_in(d, wrist_format="png") as s:
        ids = record_episodes(s, make_episodes(n_episodes=2, steps=6, width=32, height=24))
        make_dataset(s, "demos", ids)
    return d


def config(**kw):
    base = {
        "dataset": "demos",
        "observations": ["wrist_rgb", "sts_rgb", "rel_pose"],
        "profile": "cpu-small",
        "seed": 2,
        "steps": 4,
    }
    return {**base, **kw}


def test_job_trains_reports_and_registers_the_model(data_dir):
    with st.Store.open_in(data_dir) as s:
        job = jobs.create_job(s, kind="train", config=config())
        assert run_job(s, data_dir, job.id) == EXIT_OK
        done = jobs.get_job(s, job_id=job.id)
        assert done.status == "succeeded" and done.progress == 1.0
        assert [p[0] for p in done.result["loss_curve"]][-1] == 4
        assert Path(done.log_path).is_file() and "step 4/4" in Path(done.log_path).read_text()
        (model,) = models.list_models(s, job_id=job.id)
    assert (model.dataset, model.profile, model.seed) == ("demos", "cpu-small", 2)
    assert model.observation_set == "wrist_rgb,sts_rgb,rel_pose"
    assert model.id == done.result["model_id"] and model.metrics["outputs"] == 7
    policy = Policy.from_checkpoint(Path(model.checkpoint_path))
    assert policy.metadata["dataset"] == "demos" and policy.spec.n_outputs == 7


@pytest.mark.parametrize(
    "bad, msg",
    [
        ({"observations": ["wrist_rgb", "lidar"]}, "valid keys: wrist_rgb, sts_rgb"),
        ({"profile": "huge"}, "valid profiles: paper, cpu-small"),
        ({"dataset": "nope"}, "known datasets: demos"),
        ({"epochs": 3}, "unknown training config keys"),
    ],
)
def test_bad_job_config_fails_with_a_clear_message(data_dir, bad, msg):
    with st.Store.open_in(data_dir) as s:
        job = jobs.create_job(s, kind="train", config=config(**bad))
        assert run_job(s, data_dir, job.id) in (EXIT_CONFIG, 1)
        done = jobs.get_job(s, job_id=job.id)
    assert done.status == "failed" and msg in done.message


def test_cancel_flag_stops_the_job_and_records_cancelled(data_dir):
    with st.Store.open_in(data_dir) as s:
        job = jobs.create_job(s, kind="train", config=config(steps=100_000))

        def cancel_when_running() -> None:
            with st.Store.open_in(data_dir, recover=False) as other:
                while not jobs.get_job(other, job_id=job.id).message.startswith("step"):
                    time.sleep(0.05)
                jobs.request_cancel(other, job_id=job.id)

        thread = threading.Thread(target=cancel_when_running)
        thread.start()
        assert run_job(s, data_dir, job.id) == EXIT_CANCELLED
        thread.join()
        done = jobs.get_job(s, job_id=job.id)
    assert done.status == "cancelled" and "cancel flag" in done.message


def test_sigterm_cancels_a_job_process_which_a_new_job_resumes(data_dir):
    with st.Store.open_in(data_dir) as s:
        job = jobs.create_job(s, kind="train", config=config(steps=100_000))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "STS_STUDIO_OFFLINE": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "models.train_job",
            "--job-id",
            str(job.id),
            "--data",
            str(data_dir),
        ],
        cwd=REPO,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        with st.Store.open_in(data_dir, recover=False) as s:
            deadline = time.monotonic() + 120
            while not jobs.get_job(s, job_id=job.id).message.startswith("step"):
                assert proc.poll() is None, proc.stderr.read().decode()
                assert time.monotonic() < deadline, "job never started training"
                time.sleep(0.1)
            os.killpg(proc.pid, signal.SIGTERM)
            assert proc.wait(timeout=60) == EXIT_CANCELLED
            done = jobs.get_job(s, job_id=job.id)
            assert done.status == "cancelled" and "SIGTERM" in done.message
            saved = int(done.message.split("cancelled at step ")[1].split()[0])
            again = jobs.create_job(
                s, kind="train", config=config(steps=saved + 3, resume_from_job=job.id)
            )
            assert run_job(s, data_dir, again.id) == EXIT_OK
            curve = jobs.get_job(s, job_id=again.id).result["loss_curve"]
        assert curve[-1][0] == saved + 3 and curve[0][0] <= saved  # the old curve, continued
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
