"""Export and import as jobs, over HTTP and from the command line: results a user can open,
cancel leaving nothing, and bad requests answered at once with what would be valid."""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path

import pytest

from backend import store as st
from backend.jobs import runner
from studio.cli import main as cli

ROOT = Path(__file__).resolve().parents[2]
for p in (ROOT, ROOT / "tests" / "api"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
from api_helpers import served  # noqa: E402

FINAL = ("succeeded", "failed", "cancelled")


@pytest.fixture
def data(twin_data: Path, tmp_path: Path) -> Path:
    """A copy of the twin data folder (dataset ``demos``) this test may change."""
    out = tmp_path / "data"
    out.mkdir()
    for f in twin_data.glob("studio.db*"):
        shutil.copy(f, out / f.name)
    return out


def _wait(store: st.Store, job_id: int, timeout: float = 180.0) -> st.Job:
    end = time.monotonic() + timeout
    while (job := st.get_job(store, job_id=job_id)).status not in FINAL:
        assert time.monotonic() < end, job
        time.sleep(0.2)
    return job


def test_export_job_writes_under_exports_and_reports_size_and_time(data: Path) -> None:
    store = st.Store.open_in(data)
    try:
        job = runner.launch(store, "export", {"dataset": "demos", "format": "robomimic"})
        done = _wait(store, job.id)
        assert done.status == "succeeded", done.message
        assert done.progress == 1.0 and done.result is not None
        assert done.result["path"] == str(data / "exports" / "demos-robomimic.hdf5")
        assert done.result["episodes"] == 3 and done.result["bytes"] > 0
        assert Path(done.result["path"]).stat().st_size == done.result["bytes"]

        cancelled = runner.launch(store, "export", {"dataset": "demos", "name": "never"})
        runner.cancel(store, cancelled.id)
        assert _wait(store, cancelled.id).status == "cancelled"
        assert sorted(p.name for p in (data / "exports").iterdir()) == ["demos-robomimic.hdf5"]

        bad = runner.launch(store, "export", {"dataset": "demos", "format": "zip"})
        failed = _wait(store, bad.id)
        assert (
            failed.status == "failed" and "valid values: 'lerobot', 'robomimic'" in failed.message
        )
    finally:
        store.close()


def test_http_export_then_import_and_refusals(data: Path) -> None:
    with served(data) as s:
        r = s.http.post("/exports", json={"dataset": "demos", "name": "lr"})
        assert r.status_code == 201, r.text
        job = _wait(s.studio.store, r.json()["id"])
        assert job.status == "succeeded", job.message
        assert s.http.get("/exports").json() == [
            {"name": "lr", "format": "lerobot", "bytes": job.result["bytes"]}
        ]
        jobs_before = s.http.get("/jobs").json()["total"]
        refusals = [
            ("/exports", {"dataset": "nope"}, 404, "known datasets: demos"),
            ("/exports", {"dataset": "demos", "name": "lr"}, 409, "already exists"),
            ("/exports", {"dataset": "demos", "name": "../up"}, 422, "not a valid name"),
            ("/exports", {"dataset": "demos", "format": "zip"}, 422, "lerobot"),
            ("/imports", {"path": "../..", "format": "lerobot"}, 422, "leaves the data folder"),
            ("/imports", {"path": "exports/missing", "format": "lerobot"}, 404, "not found"),
            (
                "/imports",
                {"path": "exports/lr", "format": "tactile-il"},
                422,
                "dataset_parameters.json",
            ),
            (
                "/imports",
                {"path": "exports/lr", "format": "lerobot", "dataset": "demos"},
                409,
                "exists",
            ),
        ]
        for url, body, status, words in refusals:
            r = s.http.post(url, json=body)
            assert r.status_code == status and words in str(r.json()["detail"]), (url, body, r.text)
        assert s.http.get("/jobs").json()["total"] == jobs_before  # nothing was started
        assert [e["name"] for e in s.http.get("/exports").json()] == ["lr"]

        r = s.http.post(
            "/imports", json={"path": "exports/lr", "format": "lerobot", "dataset": "again"}
        )
        assert r.status_code == 201, r.text
        job = _wait(s.studio.store, r.json()["id"])
        assert job.status == "succeeded", job.message
        again = s.http.get("/datasets/again").json()
        assert len(again["episode_ids"]) == 3


def test_the_command_line_exports_imports_and_says_what_is_wrong(
    data: Path, tmp_path: Path, capsys
) -> None:
    out = tmp_path / "cli-export"
    assert cli(["export", "demos", "--out", str(out), "--data", str(data), "--codec", "h264"]) == 0
    assert "exported 3 episodes" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_info:
        cli(["export", "demos", "--out", str(out), "--data", str(data)])
    assert exit_info.value.code == 2 and "already exists" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli(["import", str(out), "--format", "tactile-il", "--data", str(data)])
    assert "is not a tactile-il dataset" in capsys.readouterr().err
    assert (
        cli(["import", str(out), "--format", "lerobot", "--data", str(data), "--dataset", "cli"])
        == 0
    )
    store = st.Store.open_in(data)
    try:
        assert len(st.resolve_dataset(store, name="cli")) == 3
    finally:
        store.close()
