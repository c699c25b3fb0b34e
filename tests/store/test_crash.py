"""A recorder killed mid-episode loses only that episode; the file stays sound."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from store_helpers import record, sts_image

from backend import store as st

HERE = Path(__file__).resolve().parent


def test_sigkill_mid_episode_aborts_only_that_episode(store_path: Path) -> None:
    store_path.parent.mkdir(parents=True)
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "recorder_process.py"), str(store_path)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        assert line.startswith("READY"), f"recorder said {line!r}"
        killed_id = int(line.split()[1])
        time.sleep(0.05)  # let it write (and be killed inside) a few more steps
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait(timeout=10)
        if proc.stdout:
            proc.stdout.close()

    with st.Store.open(store_path) as store:
        assert store.integrity_check() == "ok"
        killed = st.get_episode(store, episode_id=killed_id)
        assert killed.status == "aborted"
        assert killed.abort_reason == st.INTERRUPTED
        assert killed.step_count >= 3
        assert len(st.get_steps(store, episode_id=killed_id)) == killed.step_count
        for episode_id in range(1, killed_id):
            ep = st.get_episode(store, episode_id=episode_id)
            assert ep.status == "complete" and ep.step_count == 4
            steps = st.get_steps(store, episode_id=episode_id, images=True)
            assert len(steps) == 4
            np.testing.assert_array_equal(steps[3].images["sts"], sts_image(3))
            assert steps[3].images["wrist"].shape == (120, 212, 3)


def test_opening_does_not_abort_a_live_recording(store: st.Store) -> None:
    """A second process (a job) opening the store leaves this process's recording alone."""
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    with st.Store.open(store.path) as other:
        assert st.get_episode(other, episode_id=ep.id).status == "recording"
    assert st.recover_interrupted(store) == []
    record(store, steps=1, images=False)
    assert st.get_episode(store, episode_id=ep.id).status == "recording"
