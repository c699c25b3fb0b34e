"""Headless jobs on the twin: an episode the twin fails is aborted and kept, the job goes on."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from backend import store as st
from backend.workflows.service import collect_demos, replay_dataset, twin_failures
from sim.sts.deformation import DeformationModel


@pytest.fixture
def break_sensor_at(monkeypatch):
    """Make the STS model hit OpenCV's negative-radius assertion at its n-th frame from
    now (the reported crash; the model itself no longer gets there)."""
    solve = DeformationModel.solve

    def arm(n: int) -> None:
        calls = [0]

        def solve_then_break(self, data, wrench):
            calls[0] += 1
            if calls[0] == n:
                cv2.circle(np.zeros((4, 4), np.uint8), (1, 1), -1, 255, -1)
            return solve(self, data, wrench)

        monkeypatch.setattr(DeformationModel, "solve", solve_then_break)

    return arm


def test_a_demo_and_a_replay_the_twin_fails_are_aborted_and_the_next_ones_run(
    rig, store, break_sensor_at
):
    break_sensor_at(12)  # a few steps into the first demo
    first, second = collect_demos(rig, "GlassKnobOpen", [3, 4])
    assert first.outcome == "aborted" and "radius" in first.reason
    assert second.outcome == "success", second.reason
    assert twin_failures([first, second]) == 1
    assert rig.core.fault is None  # ready for the next episode
    broken = st.get_episode(store, episode_id=first.episode_id)
    assert broken.status == "aborted" and "radius >= 0" in broken.abort_reason
    assert broken.step_count == first.steps > 0  # what was recorded stays

    break_sensor_at(6)
    (_, failed), (_, replayed) = replay_dataset(
        rig, store, [second.episode_id, second.episode_id], fm=False, labels="first_contact"
    )
    assert failed.outcome == "aborted" and "radius" in failed.reason
    assert st.get_episode(store, episode_id=failed.episode_id).status == "aborted"
    assert replayed.outcome in ("success", "failure")
    assert st.get_episode(store, episode_id=replayed.episode_id).status == "complete"
