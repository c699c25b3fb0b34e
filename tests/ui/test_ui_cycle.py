"""Teach, replay (with the Mode switch) and review, from the UI alone."""

from __future__ import annotations

import dataclasses
import re

import pytest
from playwright.sync_api import expect
from ui_helpers import choose, click, field, fill, scripted_demo, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _replay_steps(store, raw_id):
    page = st.list_episodes(store, kind="replay", parent_id=raw_id, limit=10)
    return page.items


def _check_switch(store, replay: st.Episode) -> int:
    """The stored labels switch once, visual -> tactile; the sensor follows."""
    steps = st.get_steps(store, episode_id=replay.id)
    labels = [s.mode_label for s in steps]
    assert "tactile" in labels, f"no tactile label in replay {replay.id}: {labels}"
    k = labels.index("tactile")
    assert k >= 1 and set(labels[:k]) == {"visual"} and set(labels[k:]) == {"tactile"}
    modes = [s.sts_mode for s in steps]
    assert set(modes[:k]) == {"visual"}
    assert "tactile" in modes[k : k + 2]  # the sensor switched at the step (or one frame late)
    return k


def _some_steps_in(rig) -> None:
    """Wait until the replay has run a few steps (so the switch lands after step 0)."""
    wait_until(lambda: rig.program is not None and rig.program.progress >= 0.04, 30, "replay steps")


def _rig_speed(rig, speed: float) -> None:
    """Run the rig at ``speed`` times real time from its next period on. The replays
    run at 1x so that a click, which a loaded CI machine may take a second or two to
    deliver, lands while the replay is still running (at 6x a replay lasts ~1 s)."""
    rig.config = dataclasses.replace(rig.config, speed=speed)


def test_teach_replay_with_mode_switch_and_review(open_page, ui_studio):
    studio = ui_studio[0]
    store = studio.store
    page = open_page()
    click(page, "Take control")
    wait_text(page, "You hold control")

    # Teach: the twin's virtual human does a demo
    raw = scripted_demo(page, store)
    assert raw.status == "complete" and raw.step_count > 10
    shot(page, "cycle-1-taught")

    # Replay: start, then press the Mode switch button while it runs
    _rig_speed(studio.rig, 1.0)
    tab(page, "Replay")
    expect(field(page, "Raw demo")).to_have_value(re.compile(rf"^#{raw.id} "), timeout=10_000)
    click(page, "Start replay")
    wait_text(page, "Label now: VISUAL", timeout=30)
    _some_steps_in(studio.rig)
    click(page, "MODE SWITCH")
    shot(page, "cycle-2-switched")
    page.get_by_text(re.compile(r"Replay \d+: .* mode switch at step \d+")).filter(
        visible=True
    ).first.wait_for(timeout=60_000)
    replays = _replay_steps(store, raw.id)
    assert len(replays) == 1
    k = _check_switch(store, replays[0])
    wait_text(page, f"mode switch at step {k}", timeout=5)
    click(page, "Keep")

    # the keyboard shortcut does the same in a second replay; this one is discarded
    click(page, "Start replay")
    wait_text(page, "Label now: VISUAL", timeout=30)
    page.mouse.click(600, 600)  # focus the page (the 3-D canvas), not a text field
    _some_steps_in(studio.rig)
    page.keyboard.press("m")
    page.get_by_text(re.compile(r"Replay \d+: .* mode switch at step \d+")).filter(
        visible=True
    ).first.wait_for(timeout=60_000)
    second = wait_until(
        lambda: [e for e in _replay_steps(store, raw.id) if e.id != replays[0].id], 10, "replay 2"
    )[0]
    _check_switch(store, second)
    choose(page, "Discard reason", "human error")
    click(page, "Discard")
    wait_text(page, "Press Discard again", timeout=10)  # asks once ...
    assert st.get_episode(store, episode_id=second.id).status == "complete"
    click(page, "Discard")  # ... and the second press discards
    wait_text(page, "discarded (discarded: human error)", timeout=10)
    assert st.get_episode(store, episode_id=second.id).deleted_reason == "discarded: human error"
    _rig_speed(studio.rig, 6.0)

    # Review: the kept replay, scrubbed to its last step
    tab(page, "Review")
    choose(page, "Kind", "replay")
    click(page, "Search (failed first)")
    wait_text(page, f"Episode {replays[0].id}", timeout=10)
    slider = page.get_by_role("slider").filter(visible=True).first
    slider.focus()
    slider.press("End")
    wait_text(page, "label tactile", timeout=10)
    shot(page, "cycle-3-review")

    # the kept replay becomes a dataset the Train tab offers
    fill(page, "Dataset name", "ui-replays")
    click(page, "Save matches as a dataset")
    wait_until(lambda: st.list_datasets(store), 10, "the dataset")
    assert st.resolve_dataset(store, name="ui-replays") == [replays[0].id]
    tab(page, "Train")
    click(page, "Refresh datasets")
    expect(field(page, "Dataset")).to_have_value("ui-replays", timeout=10_000)
    fill(page, "Steps (0 = profile)", "1")
    click(page, "Launch training")
    job = wait_until(lambda: st.list_jobs(store, kind="train").items, 10, "a train job")[0]
    assert job.config["dataset"] == "ui-replays" and job.config["steps"] == 1
    final = ("succeeded", "failed", "cancelled")
    done = wait_until(
        lambda: (j := st.get_job(store, job_id=job.id)).status in final and j, 120, "training"
    )
    assert done.status == "succeeded", done.message
    wait_text(page, f"Job {job.id}", timeout=10)
    wait_text(page, "succeeded", timeout=10)
    shot(page, "cycle-4-trained")
