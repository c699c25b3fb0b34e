"""Evaluating a trained policy on the twin: rollouts stored as episodes with verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from models_store_helpers import train_tiny_model

from backend import store as st
from models.evaluate import evaluate
from models.policy import Policy
from studio.cli import main


@pytest.fixture
def trained(tmp_path):
    """A data folder with a (barely) trained cpu-small policy on all observations."""
    d = tmp_path / "data"
    return d, train_tiny_model(d)


def test_eval_cli_stores_each_rollout_with_the_policy(trained, capsys):
    d, model = trained
    args = [
        "eval",
        str(model.id),
        "--task",
        "GlassKnobOpen",
        "--episodes",
        "2",
        "--max-steps",
        "3",
        "--data",
        str(d),
    ]
    assert main(args) == 0
    assert "success rate 0%" in capsys.readouterr().out
    with st.Store.open_in(d) as s:
        page = st.list_episodes(s, kind="rollout", order="oldest")
        assert page.total == 2
        assert [e.seed for e in page.items] == [1000, 1001]
        for ep in page.items:
            assert ep.policy_id == model.id and ep.status == "complete" and ep.step_count == 3
            steps = st.get_steps(s, episode_id=ep.id, images=True)
            assert all(len(step.action) == 7 and np.all(np.isfinite(step.action)) for step in steps)
            assert steps[0].images["sts"].shape == (120, 212, 3)
            for step in steps:  # the commanded mode is in effect for the frame after it
                assert step.sts_mode == ("tactile" if step.action[6] > 0 else "visual")


def test_full_rollout_gets_the_twins_verdict(trained):
    d, model = trained
    policy = Policy.from_checkpoint(model.checkpoint_path)
    with st.Store.open_in(d) as s:
        summary = evaluate(policy, "FlatHandleClose", [7], store=s, policy_id=model.id)
        (r,) = summary.rollouts
        ep = st.get_episode(s, episode_id=r.episode_id)
    assert r.steps <= 120 and r.reason
    if ep.status == "aborted":  # a barely trained policy may steer out of the workspace
        assert not r.success and ep.abort_reason == r.reason and "refused" in r.reason
    else:
        assert ep.outcome == ("success" if r.success else "failure")
        if not r.success:
            assert ep.failure_reason == r.reason


def test_unknown_model_exits_2_listing_known_ids(trained, capsys):
    d, model = trained
    with pytest.raises(SystemExit) as info:
        main(["eval", "999", "--data", str(d)])
    assert info.value.code == 2
    assert f"known model ids: [{model.id}]" in capsys.readouterr().err


def test_eval_job_reports_per_episode_and_can_be_cancelled(trained):
    import threading
    import time

    from backend.store import jobs
    from models.eval_job import EXIT_CANCELLED, EXIT_OK, run_job

    d, model = trained
    with st.Store.open_in(d) as s:
        job = jobs.create_job(
            s,
            kind="evaluate",
            config={
                "model_id": model.id,
                "task": "FlatHandleOpen",
                "episodes": 2,
                "max_steps": 2,
                "physics_seed": 3,
            },
        )
        assert run_job(s, d, job.id) == EXIT_OK
        done = jobs.get_job(s, job_id=job.id)
        assert done.status == "succeeded" and done.progress == 1.0
        assert [r["seed"] for r in done.result["rollouts"]] == [1000, 1001]
        for row in done.result["rollouts"]:  # through the rig, with the drawn physics
            settings = st.get_episode(s, episode_id=row["episode_id"]).settings
            assert settings["through"] == "rig" and settings["physics"]["seed"] == 3

        long = jobs.create_job(
            s,
            kind="evaluate",
            config={"model_id": model.id, "task": "FlatHandleOpen", "episodes": 50},
        )

        def cancel_after_first_episode() -> None:
            with st.Store.open_in(d, recover=False) as other:
                while not jobs.get_job(other, job_id=long.id).message.startswith("episode 1/"):
                    time.sleep(0.05)
                jobs.request_cancel(other, job_id=long.id)

        thread = threading.Thread(target=cancel_after_first_episode)
        thread.start()
        assert run_job(s, d, long.id) == EXIT_CANCELLED
        thread.join()
        assert jobs.get_job(s, job_id=long.id).status == "cancelled"
        cancelled = st.list_episodes(s, kind="rollout", order="oldest").items[-1]
        assert cancelled.status == "aborted" and cancelled.abort_reason == "evaluation cancelled"
        rows = jobs.get_job(s, job_id=long.id).result["rollouts"]
        assert rows and cancelled.id not in [r["episode_id"] for r in rows]

        bad = jobs.create_job(s, kind="evaluate", config={"model_id": model.id, "task": "Fly"})
        run_job(s, d, bad.id)
        assert "valid tasks: FlatHandleOpen" in jobs.get_job(s, job_id=bad.id).message


def test_a_rollout_the_twin_fails_is_aborted_and_the_evaluation_goes_on(
    trained, capsys, monkeypatch
):
    """The reported crash, injected: in the second rollout's third rendered frame after its
    reset the sensor model hits OpenCV's negative-radius assertion (the drawing itself
    now skips such dots)."""
    import json

    import cv2

    from backend.rig.twin_robot import TwinRobot
    from sim.sts.deformation import DeformationModel

    d, model = trained
    solve = DeformationModel.solve
    reset_task = TwinRobot.reset_task
    frames_since = {"seed": None, "n": 0}

    def reset_and_count(self, task, seed=None, *a, **k):
        frames_since.update(seed=seed, n=0)
        return reset_task(self, task, seed, *a, **k)

    def solve_and_break_once(self, data, wrench):
        out = solve(self, data, wrench)
        if frames_since["seed"] == 1001:
            frames_since["n"] += 1
            if frames_since["n"] == 5:  # reference, start mode, steps 1-2, then step 3 breaks
                cv2.circle(np.zeros((4, 4), np.uint8), (1, 1), -1, 255, -1)
        return out

    monkeypatch.setattr(TwinRobot, "reset_task", reset_and_count)
    monkeypatch.setattr(DeformationModel, "solve", solve_and_break_once)
    args = ["eval", str(model.id), "--task", "GlassKnobOpen", "--episodes", "3"]
    assert main([*args, "--max-steps", "4", "--data", str(d), "--json"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["twin_failures"] == 1 and summary["policy_failures"] == 2
    assert "1 twin failures" in out
    with st.Store.open_in(d) as s:
        eps = st.list_episodes(s, kind="rollout", order="oldest").items
    assert [e.seed for e in eps] == [1000, 1001, 1002]
    assert [e.status for e in eps] == ["complete", "aborted", "complete"]
    assert [e.step_count for e in (eps[0], eps[2])] == [4, 4]
    broken = eps[1]
    assert "render_sts failed: error:" in broken.abort_reason
    assert "radius" in broken.abort_reason
    assert 1 <= broken.step_count < 4  # the steps before the failure are kept
    (row,) = [r for r in summary["rollouts"] if r["twin_failure"]]
    assert row["seed"] == 1001 and row["episode_id"] == broken.id
    assert row["reason"].startswith("twin failure: ") and "radius" in row["reason"]


def test_a_barely_trained_policy_never_trips_the_twin_on_any_task(trained):
    """A two-step policy's actions are as arbitrary as a policy's get: on every task its
    rollouts end at the cut or with the policy refused by the safety checks, none failing
    in the twin, and one rig serves them all."""
    from backend.workflows.headless import HeadlessRig
    from sim.tasks import TASKS

    _d, model = trained
    policy = Policy.from_checkpoint(model.checkpoint_path)
    rig = HeadlessRig()
    try:
        for task in TASKS:
            summary = evaluate(policy, task, [1009, 7], max_steps=6, rig=rig)
            assert summary.twin_failures == 0, [r.reason for r in summary.rollouts]
            for r in summary.rollouts:
                assert r.steps == 6 or "refused" in r.reason or "safety" in r.reason, r
    finally:
        rig.close()
