"""Calibrations, datasets, jobs and models: the rows the workflows build on."""

from __future__ import annotations

import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
from store_helpers import record

from backend import store as st


def _png() -> bytes:
    return cv2.imencode(".png", np.full((8, 8, 3), 128, np.uint8))[1].tobytes()


def test_calibrations_are_versioned_and_one_is_active(store: st.Store) -> None:
    assert st.active_calibration(store) is None
    a = st.create_calibration(
        store, params={"A": [1.0, 2.0]}, fit_report={"r2": [0.98]}, plots={"normal": _png()}
    )
    b = st.create_calibration(store, params={"A": [1.1, 2.1]}, activate=True)
    assert (a.version, b.version) == (1, 2) and b.active and not a.active
    assert st.active_calibration(store).id == b.id  # type: ignore[union-attr]
    assert st.activate_calibration(store, calibration_id=a.id).active
    assert st.active_calibration(store).id == a.id  # type: ignore[union-attr]
    assert not st.get_calibration(store, calibration_id=b.id).active
    assert [c.version for c in st.list_calibrations(store)] == [2, 1]
    full = st.get_calibration(store, calibration_id=a.id, with_plots=True)
    assert full.plot_names == ["normal"] and full.plots["normal"] == _png()
    assert st.get_calibration_plot(store, calibration_id=a.id, name="normal") == _png()
    with pytest.raises(st.NotFound, match="has: normal"):
        st.get_calibration_plot(store, calibration_id=a.id, name="shear")
    with pytest.raises(st.InvalidValue, match="PNG bytes"):
        st.create_calibration(store, params={}, plots={"x": b"GIF89a"})
    with pytest.raises(st.NotFound, match="calibration 9"):
        st.activate_calibration(store, calibration_id=9)


def test_datasets_freeze_a_selection_and_remember_the_query(store: st.Store) -> None:
    cal = st.create_calibration(store, params={"A": 1})
    raw = [record(store, steps=1, images=False) for _ in range(3)]
    reps = [
        record(store, steps=1, images=False, kind="replay", parent_id=r.id, calibration_id=cal.id)
        for r in raw
    ]
    st.annotate_episode(store, episode_id=reps[1].id, labels=["forcematch"])
    ds = st.create_dataset(
        store, name="replays-v1", filter=st.EpisodeFilter(kind="replay"), description="all replays"
    )
    assert ds.episode_ids == [r.id for r in reps] and ds.calibration_id == cal.id
    assert ds.query == {"kind": "replay", "status": "complete", "include_deleted": False}

    record(store, steps=1, images=False, kind="replay", parent_id=raw[0].id, calibration_id=cal.id)
    assert st.resolve_dataset(store, name="replays-v1") == [r.id for r in reps]  # frozen
    st.delete_episode(store, episode_id=reps[0].id, reason="bad contact")
    assert st.resolve_dataset(store, name="replays-v1") == [reps[1].id, reps[2].id]
    assert len(st.resolve_dataset(store, name="replays-v1", skip_deleted=False)) == 3

    mine = st.create_dataset(store, name="raw-two", episode_ids=[raw[2].id, raw[0].id])
    assert mine.episode_ids == [raw[2].id, raw[0].id] and mine.query is None
    assert [d.name for d in st.list_datasets(store)] == ["raw-two", "replays-v1"]

    with pytest.raises(st.Conflict, match="already exists"):
        st.create_dataset(store, name="raw-two", episode_ids=[raw[1].id])
    with pytest.raises(st.InvalidValue, match="not a valid name"):
        st.create_dataset(store, name="../x", episode_ids=[raw[1].id])
    with pytest.raises(st.InvalidValue, match="exactly one"):
        st.create_dataset(store, name="x", episode_ids=[1], filter=st.EpisodeFilter())
    with pytest.raises(st.InvalidValue, match="is deleted; datasets hold complete"):
        st.create_dataset(store, name="x", episode_ids=[reps[0].id])
    with pytest.raises(st.InvalidValue, match="no episodes selected"):
        st.create_dataset(store, name="x", filter=st.EpisodeFilter(task="NoSuchTask"))
    with pytest.raises(st.NotFound, match="dataset 'nope' not found; known datasets: raw-two, "):
        st.resolve_dataset(store, name="nope")


def test_job_lifecycle_progress_and_cancel(store: st.Store) -> None:
    job = st.create_job(store, kind="train", config={"dataset": "d", "steps": 100})
    assert job.status == "queued" and job.progress == 0 and job.started_at is None
    job = st.update_job(store, job_id=job.id, status="running", pid=1234, log_path="jobs/1.log")
    assert job.started_at is not None and job.pid == 1234
    job = st.update_job(store, job_id=job.id, progress=0.5, message="step 50")
    assert (job.progress, job.message) == (0.5, "step 50")
    job = st.request_cancel(store, job_id=job.id)
    assert job.cancel_requested and job.status == "running"
    job = st.update_job(store, job_id=job.id, status="cancelled")
    assert job.ended_at is not None
    with pytest.raises(st.Conflict, match="already cancelled"):
        st.update_job(store, job_id=job.id, progress=0.9)

    queued = st.create_job(store, kind="export", config={})
    assert st.request_cancel(store, job_id=queued.id).status == "cancelled"
    with pytest.raises(st.Conflict, match="nothing to cancel"):
        st.request_cancel(store, job_id=queued.id)
    assert st.list_jobs(store, status="cancelled").total == 2
    assert st.list_jobs(store, kind="train").items[0].id == job.id

    other = st.create_job(store, kind="train", config={})
    with pytest.raises(st.InvalidValue, match=r"0\.\.1"):
        st.update_job(store, job_id=other.id, progress=1.5)
    with pytest.raises(st.InvalidValue, match="'queued', 'running'"):
        st.update_job(store, job_id=other.id, status="done")
    with pytest.raises(st.InvalidValue, match="can move to queued, running"):
        st.update_job(store, job_id=other.id, status="succeeded")
    with pytest.raises(st.NotFound, match="job 99"):
        st.get_job(store, job_id=99)


def test_models_record_where_a_checkpoint_came_from(store: st.Store) -> None:
    ep = record(store, steps=1, images=False)
    st.create_dataset(store, name="d1", episode_ids=[ep.id])
    job = st.create_job(store, kind="train", config={})
    m = st.register_model(
        store,
        job_id=job.id,
        dataset="d1",
        observation_set="wrist+sts+pose",
        profile="cpu-small",
        seed=1,
        checkpoint_path="models/1/last.pt",
        metrics={"loss": 0.01},
    )
    assert st.get_model(store, model_id=m.id).metrics == {"loss": 0.01}
    assert [x.id for x in st.list_models(store, dataset="d1")] == [m.id]
    assert st.list_models(store, job_id=job.id + 1) == []
    with pytest.raises(st.NotFound, match="dataset 'd2'"):
        st.register_model(
            store, dataset="d2", observation_set="sts", profile="paper", checkpoint_path="x.pt"
        )
    rollout = st.begin_episode(store, kind="rollout", task="FlatHandleOpen", policy_id=m.id)
    assert rollout.policy_id == m.id
    page = st.list_episodes(store, policy_id=m.id, status="recording")
    assert page.to_dict()["items"][0]["id"] == rollout.id and page.to_dict()["total"] == 1
    with pytest.raises(st.NotFound, match="model 42"):
        st.begin_episode(store, kind="rollout", task="FlatHandleOpen", policy_id=42)


def test_jobs_whose_process_died_are_marked_failed(store: st.Store) -> None:
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    dead = st.create_job(store, kind="train", config={})
    st.update_job(store, job_id=dead.id, status="running", pid=gone.pid)
    alive = st.create_job(store, kind="train", config={})
    st.update_job(store, job_id=alive.id, status="running", pid=os.getpid())
    assert st.fail_orphaned_jobs(store) == [dead.id]
    failed = st.get_job(store, job_id=dead.id)
    assert failed.status == "failed" and "without reporting" in failed.message
    assert st.get_job(store, job_id=alive.id).status == "running"
