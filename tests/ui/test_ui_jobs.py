"""Train and Evaluate tabs follow jobs from the store: progress, loss curve, log tail,
cancel; the results table. The jobs here report through the store the way
``python -m models.train_job`` / ``models.eval_job`` do, without a process (a real
training job launched from the UI is in test_ui_cycle)."""

from __future__ import annotations

import pytest
from ui_helpers import choose, click, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = pytest.mark.browser


def _train_job(store, data_dir) -> int:
    job = st.create_job(
        store,
        kind="train",
        config={"dataset": "demo", "observations": "all", "profile": "cpu-small", "seed": 0},
    )
    log = data_dir / "jobs" / f"job-{job.id}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    log.write_text("".join(f"INFO models: step {i}/10 loss {1.0 / i:.3f}\n" for i in (1, 2, 3)))
    st.update_job(
        store,
        job_id=job.id,
        status="running",
        progress=0.3,
        message="step 3/10 loss 0.333 lr 0.001",
        log_path=str(log),
        result={"loss_curve": [[1, 1.0], [2, 0.5], [3, 0.333]]},
    )
    return job.id


def _eval_job(store) -> int:
    job = st.create_job(store, kind="evaluate", config={"model_id": 1, "task": "FlatHandleOpen"})
    rows = [
        {"seed": 1000, "success": True, "reason": "", "steps": 60, "episode_id": None},
        {"seed": 1001, "success": False, "reason": "timeout", "steps": 120, "episode_id": None},
    ]
    st.update_job(store, job_id=job.id, status="running")
    st.update_job(
        store,
        job_id=job.id,
        status="succeeded",
        message="FlatHandleOpen: 50% success over 2 episodes",
        result={"model_id": 1, "task": "FlatHandleOpen", "rollouts": rows, "success_rate": 0.5},
    )
    return job.id


def test_train_and_evaluate_tabs_follow_jobs(open_page, ui_studio):
    studio = ui_studio[0]
    train_id = _train_job(studio.store, studio.data_dir)
    eval_id = _eval_job(studio.store)
    page = open_page()

    tab(page, "Train")
    click(page, "Refresh jobs")
    choose(page, "Job", f"#{train_id} ")
    wait_text(page, "step 3/10 loss 0.333", timeout=10)
    wait_text(page, "INFO models: step 2/10", timeout=10)  # log tail
    shot(page, "train-job")
    click(page, "Cancel job")
    wait_until(
        lambda: st.get_job(studio.store, job_id=train_id).cancel_requested, 10, "cancel flag"
    )

    tab(page, "Evaluate")
    click(page, "Refresh jobs")
    choose(page, "Job", f"#{eval_id} ")
    wait_text(page, "success rate", timeout=10)
    wait_text(page, "timeout", timeout=5)
    shot(page, "evaluate-results")
