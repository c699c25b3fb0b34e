"""Policy rollouts through the rig: over HTTP with steps recorded as the rig records a
replay's (F~, the STS contact flag, the mode the policy chose, ground truth), and a
policy whose action is not finite or over the caps aborted with the reason stored."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import torch
from models_store_helpers import train_tiny_model

from backend import store as st
from backend.workflows.headless import HeadlessRig
from backend.workflows.programs import PROGRAMS
from models.policy import Policy
from models.rollout_program import PROGRAMS as ROLLOUT
from models.rollout_program import rollout_program
from tests.api.api_helpers import served

ALICE = {"X-Client-Id": "alice"}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A data folder with a (barely) trained cpu-small policy on all observations."""
    d = tmp_path_factory.mktemp("rollout") / "data"
    return d, train_tiny_model(d)


def _steady(model, bias: list[float]) -> Policy:
    """The trained policy with its head set to output ``bias`` whatever it sees."""
    policy = Policy.from_checkpoint(Path(model.checkpoint_path))
    with torch.no_grad():
        policy.net.head.weight.zero_()
        policy.net.head.bias.copy_(torch.tensor(bias))
    return policy


def test_a_rollout_over_http_records_steps_as_the_rig_does(trained, tmp_path):
    d, model = trained
    programs = {**PROGRAMS, **ROLLOUT}
    with served(d, robot="twin", realtime=False, programs=programs, lease_ttl_s=60.0) as s:
        assert s.http.post("/rig/lease", headers=ALICE).status_code == 200
        r = s.http.post(
            "/rig/programs/rollout",
            json={"model_id": model.id, "task": "GlassKnobOpen", "seed": 1000, "max_steps": 12},
            headers=ALICE,
        )
        assert r.status_code == 202, r.text
        run_id = r.json()["id"]
        end = time.monotonic() + 120
        while (run := s.http.get(f"/rig/program/runs/{run_id}").json())["status"] == "running":
            assert time.monotonic() < end, run
            time.sleep(0.1)
        assert run["status"] == "succeeded", run
        result = run["result"]
        ep = s.http.get(f"/episodes/{result['episode_id']}").json()
        assert ep["kind"] == "rollout" and ep["policy_id"] == model.id
        assert ep["step_count"] == result["steps"] > 0
        steps = s.http.get(f"/episodes/{ep['id']}/steps").json()
        for step in steps:  # as a replay's steps: F~ in tactile mode, the flag, the truth
            assert (step["wrench"] is not None) == (step["sts_mode"] == "tactile")
            assert isinstance(step["contact"], bool)
            assert step["ground_truth"] and len(step["action"]) == 7
            assert step["mode_label"] == step["sts_mode"]
        # a bad body is refused with the field named, and starts nothing
        r = s.http.post("/rig/programs/rollout", json={"model_id": 0}, headers=ALICE)
        assert r.status_code == 422 and "model_id" in r.json()["detail"]
        # an unknown model is a 404 at submission, listing the known ones
        r = s.http.post("/rig/programs/rollout", json={"model_id": 99}, headers=ALICE)
        assert r.status_code == 404 and f"known model ids: [{model.id}]" in r.json()["detail"]


@pytest.mark.parametrize(
    ("bias", "why"),
    [
        ([float("nan")] * 7, "non-finite action"),
        ([0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], "exceeds"),  # 20 cm in one 0.1 s step
    ],
)
def test_a_refused_policy_action_aborts_the_rollout(trained, bias, why):
    d, model = trained
    with st.Store.open_in(d) as store:
        rig = HeadlessRig(store=store)
        try:
            res = rig.run(rollout_program, _steady(model, bias), "FlatHandleOpen", 1000)
        finally:
            rig.close()
        assert res.aborted and res.outcome == "failure" and why in res.reason
        # the reason says where the finger stood: refused at once, it never reached it
        assert res.reason.endswith("; the finger never touched the handle")
        ep = st.get_episode(store, episode_id=res.episode_id)
        assert ep.status == "aborted" and why in (ep.abort_reason or "")


def test_a_tactile_policy_sees_and_records_f_tilde(trained):
    d, model = trained
    # steady 1 mm steps down the tool axis, sensor tactile: F~ in every recorded step
    policy = _steady(model, [0.0, 0.0, 0.001, 0.0, 0.0, 0.0, 1.0])
    with st.Store.open_in(d) as store:
        rig = HeadlessRig(store=store)
        try:
            res = rig.run(rollout_program, policy, "GlassKnobOpen", 1000, max_steps=8)
        finally:
            rig.close()
        assert not res.aborted and res.steps == 8
        steps = st.get_steps(store, episode_id=res.episode_id)
        assert [s.sts_mode for s in steps] == ["tactile"] * 8
        assert all(s.wrench is not None and np.all(np.isfinite(s.wrench)) for s in steps)
        moved = np.array(steps[-1].measured_pose[:3]) - np.array(steps[0].measured_pose[:3])
        assert np.linalg.norm(moved) > 0.003  # the arm followed the policy
