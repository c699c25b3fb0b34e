"""The rig thread records while HTTP handlers read and a job process writes."""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

from store_helpers import record

from backend import store as st

HERE = Path(__file__).resolve().parent


def test_writer_thread_readers_and_a_job_process_at_once(store: st.Store) -> None:
    job = st.create_job(store, kind="train", config={"steps": 10})
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "job_process.py"), str(store.path), str(job.id), "60"]
    )
    errors: list[BaseException] = []
    done = threading.Event()
    recorded = [0]

    def writer() -> None:
        try:  # keep recording while the job process writes too
            while recorded[0] < 4 or (proc.poll() is None and recorded[0] < 60):
                record(store, steps=8)
                recorded[0] += 1
        except BaseException as exc:
            errors.append(exc)
        finally:
            done.set()

    def reader() -> None:
        try:
            while not done.is_set():
                page = st.list_episodes(store, limit=100)
                for ep in page.items:
                    if ep.status == "complete":
                        steps = st.get_steps(store, episode_id=ep.id, images=True)
                        assert len(steps) == ep.step_count == 8
                        assert all(set(s.images) == {"wrist", "sts"} for s in steps)
                    else:  # caught mid-recording: never more steps than reported later
                        assert ep.status == "recording" and ep.step_count <= 8
                progress = st.get_job(store, job_id=job.id).progress
                assert 0.0 <= progress <= 1.0
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=writer)] + [
        threading.Thread(target=reader) for _ in range(3)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert proc.wait(timeout=60) == 0
    assert not errors, errors
    assert st.list_episodes(store).total == recorded[0] >= 4
    finished = st.get_job(store, job_id=job.id)
    assert finished.status == "succeeded" and finished.progress == 1.0
    assert finished.result == {"updates": 60}
    assert store.integrity_check() == "ok"


def test_each_thread_gets_its_own_connection(store: st.Store) -> None:
    seen: list[object] = []
    t = threading.Thread(target=lambda: seen.append(store.db))
    t.start()
    t.join()
    assert seen[0] is not store.db
