"""A live rollout from the Evaluate tab: the rig runs the policy, the Live panel shows
it while it runs, and Stop holds the arm and keeps the steps so far (aborted)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch
from ui_helpers import button, choose, click, shot, tab, wait_text, wait_until

from backend import store as st
from models.checkpoint import load_checkpoint, save_checkpoint
from models.synthetic import make_episodes
from studio.cli import main
from tests.models.models_store_helpers import make_dataset, record_episodes

pytestmark = pytest.mark.browser


def _steady(path: Path) -> None:
    """Rewrite a (barely) trained checkpoint so the policy holds still in tactile mode: a
    policy trained for 2 steps wanders out of the workspace within seconds."""
    ckpt = load_checkpoint(path)
    ckpt.model["head.weight"].zero_()
    ckpt.model["head.bias"].copy_(torch.tensor([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
    save_checkpoint(path, ckpt)


def test_a_live_rollout_shows_in_live_and_stop_holds_the_arm(open_page, ui_studio):
    studio = ui_studio[0]
    rig, store = studio.rig, studio.store
    ids = record_episodes(store, make_episodes(2, 5, width=212, height=120))
    make_dataset(store, "rollout-demos", ids)
    assert main(["train", "rollout-demos", "--steps", "2", "--data", str(studio.data_dir)]) == 0
    (model,) = st.list_models(store)
    _steady(Path(model.checkpoint_path))
    page = open_page()
    click(page, "Take control")
    wait_text(page, "You hold control")
    speed = rig.config.speed
    rig.config = dataclasses.replace(rig.config, speed=1.0)  # 12 s at most: time to watch
    try:
        tab(page, "Evaluate")
        click(page, "Refresh models")
        choose(page, "Model", f"#{model.id} ")
        click(page, "Roll out live")
        wait_text(page, "Program rollout: running", timeout=60)  # the Live panel
        wait_until(lambda: (rig.latest.recording or {}).get("steps", 0) >= 3, 60, "3 steps")
        shot(page, "evaluate-live-rollout")
        button(page, "Stop").click()
        wait_until(lambda: rig.program is None, 30, "the rollout to stop")
        held = rig.latest.tool_pos.copy()
        page.wait_for_timeout(1000)
        assert np.linalg.norm(rig.latest.tool_pos - held) < 0.005  # the arm holds
        assert not rig.latest.freedrive
    finally:
        rig.config = dataclasses.replace(rig.config, speed=speed)
    wait_text(page, "Rollout cancelled", timeout=30)
    ep = st.list_episodes(store, kind="rollout", limit=1).items[0]
    assert ep.status == "aborted" and ep.policy_id == model.id and ep.step_count >= 3
    assert "stopped by ui-" in (ep.abort_reason or "")
