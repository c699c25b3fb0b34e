"""A job leaves the studio its core: fewer threads than cores, a lower priority.

The job runner sizes a job's thread pools from the cores the studio leaves it and the
job process lowers its own priority, so the rig's 10 Hz tick and the UI win a core
whenever they need one; an explicit OMP_NUM_THREADS of the user is kept.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from backend.jobs.resources import NICE_ENV, THREADS_ENV, job_environment, job_threads

_CHILD = """
import json, os
from backend.jobs.resources import apply_in_job
from models.devices import configure_threads
applied = apply_in_job()
threads = configure_threads()
import torch
print(json.dumps({"nice": os.nice(0), "threads": threads,
                  "interop": torch.get_num_interop_threads(),
                  "omp": os.environ["OMP_NUM_THREADS"], "applied": applied}))
"""


def test_a_job_gets_the_cores_the_studio_leaves() -> None:
    assert job_threads(cores=2) == 1
    assert job_threads(cores=1) == 1  # a one-core machine still trains
    assert job_threads(cores=16, reserved=2) == 14


def test_an_explicit_thread_setting_of_the_user_is_kept() -> None:
    env = job_environment({"OMP_NUM_THREADS": "3"}, threads=1)
    assert env["OMP_NUM_THREADS"] == "3" and env[THREADS_ENV] == "3"
    assert env["MKL_NUM_THREADS"] == "1" and env[NICE_ENV] == "10"


def test_a_job_process_runs_niced_with_its_thread_counts() -> None:
    env = job_environment(
        {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}, threads=1
    )
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["nice"] >= 10, got
    assert got["threads"] == 1 and got["interop"] == 1 and got["omp"] == "1", got
