"""The Mode switch a person can hit: a replay on the twin at 0.25x after a count-in, the
contact cue in the Live STS view, the M key pressed a person's reaction time after the
cue shows, and the label lands within 2 steps of the twin's true first contact. The
press-to-label latency is printed (run with -s to see it)."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import re
import threading
import time

import pytest
from ui_helpers import (
    browser_at_operator_priority,
    choose,
    click,
    scripted_demo,
    shot,
    tab,
    viser_client,
    wait_text,
    wait_until,
)

from backend import store as st
from backend.workflows.service import copied_switch

pytestmark = [pytest.mark.browser, pytest.mark.slow]


#: ms from seeing the cue to pressing the key: a person's simple visual reaction time
#: (about 200-250 ms); the test's operator waits this long after the cue shows
REACTION_MS = 250
#: JS: the wall time (ms) at which the Live STS view's "● CONTACT" cue is visible, else false
_CUE_SHOWN = """() => {
    for (const el of document.querySelectorAll("span")) {
        if (/●\\s*CONTACT/.test(el.textContent) && el.offsetParent !== null) return Date.now();
    }
    return false;
}"""


def watch_for_cue(page, timeout_s: float = 120.0) -> float:
    """Wall time (ms, the page's clock, this machine's) at which the contact cue showed,
    looked for every 20 ms as an operator watching the view would. (A locator's wait_for
    backs off to a look every 500 ms, more than a step at 0.25x: that was the test's own
    lag, not the studio's.)"""
    return page.wait_for_function(_CUE_SHOWN, polling=20, timeout=timeout_s * 1e3).json_value()


def first_contact_published(rig) -> concurrent.futures.Future[float]:
    """The wall time (s) at which the rig publishes its first snapshot of the replay
    whose truth has the finger on the handle (a watcher thread on the snapshot hub)."""
    done: concurrent.futures.Future[float] = concurrent.futures.Future()

    def watch() -> None:
        seq, deadline = -1, time.monotonic() + 120
        while time.monotonic() < deadline:
            snap = rig.hub.wait_newer(seq, timeout=1.0)
            if snap is None:
                continue
            seq = snap.seq
            rec = snap.recording or {}
            if (snap.truth or {}).get("handle_contact") and rec.get("kind") == "replay":
                done.set_result(snap.wall_time)
                return
        done.set_exception(TimeoutError("no contact snapshot in 120 s"))

    threading.Thread(target=watch, daemon=True).start()
    return done


def correct_in_review(page, replay_id: int, switched: int, target: int, who: str) -> None:
    """In Review: open the replay, scrub to ``target`` and set the mode switch there."""
    tab(page, "Review")
    choose(page, "Kind", "replay")
    click(page, "Search (failed first)")
    choose(page, "Episode", f"#{replay_id} ")
    wait_text(page, f"recorded switch: step {switched}", timeout=30)
    slider = page.get_by_role("slider").filter(visible=True).first
    slider.focus()
    slider.press("Home")
    for _ in range(target):
        slider.press("ArrowRight")
    wait_text(page, f"step {target} · t", timeout=30)
    click(page, "Set the mode switch to this step")
    wait_text(page, f"corrected to step {target} by {who}", timeout=30)


def test_mode_switch_at_a_quarter_speed_lands_on_the_true_first_contact(open_page, ui_studio):
    studio, service = ui_studio
    rig, store = studio.rig, studio.store
    page, session = viser_client(service.app, open_page)
    click(page, "Take control")
    wait_text(page, "You hold control")
    raw = scripted_demo(page, store)

    # the operator's browser at the normal priority (see the helper)
    with browser_at_operator_priority() as raised:
        assert raised, "found no Chromium process of this test's to run at normal priority"
        speed = rig.config.speed
        rig.config = dataclasses.replace(rig.config, speed=1.0)  # the twin in real time ...
        try:
            tab(page, "Replay")
            choose(page, "Replay speed (twin)", "0.25x")  # ... and the replay at a quarter
            # the count-in stays at its default (3 s)
            click(page, "Refresh list")
            choose(page, "Raw demo", f"#{raw.id} ")
            click(page, "Start replay")
            wait_text(page, "count-in", timeout=30)
            page.mouse.click(600, 650)  # focus the 3-D view (the floor), not a text field
            published = first_contact_published(rig)
            # the operator watches the STS view and presses M when it shows contact
            seen = watch_for_cue(page) / 1e3
            page.wait_for_timeout(REACTION_MS)
            pressed = time.time()
            page.keyboard.press("m")
            wait_text(page, "Press landed at step", timeout=30)
            shot(page, "mode-switch-landed")
            page.get_by_text(re.compile(r"Replay \d+: .* mode switch at step \d+")).filter(
                visible=True
            ).first.wait_for(timeout=120_000)
        finally:
            rig.config = dataclasses.replace(rig.config, speed=speed)

    replay = st.list_episodes(store, kind="replay", parent_id=raw.id, limit=1).items[0]
    steps = st.get_steps(store, episode_id=replay.id)
    touched = [k for k, s in enumerate(steps) if (s.ground_truth or {}).get("handle_contact")]
    assert touched, "the replay never touched the handle"
    labels = [s.mode_label for s in steps]
    assert "tactile" in labels
    switched = labels.index("tactile")
    panel = session.panels["replay"]
    arrived, landed = panel.press_wall
    print(
        f"\ncontact published -> cue shown in the page {1e3 * (seen - published.result(5)):.0f} ms, "
        f"cue shown in the page -> key press {1e3 * (pressed - seen):.0f} ms (reaction), "
        f"key press -> studio {1e3 * (arrived - pressed):.0f} ms, "
        f"studio -> labelled step {panel.latency_ms:.0f} ms, total {1e3 * (landed - pressed):.0f} ms; "
        f"switch at step {switched}, true first contact at step {touched[0]}"
    )
    assert abs(switched - touched[0]) <= 2, (switched, touched[0])
    wait_text(page, f"mode switch at step {switched}", timeout=10)
    click(page, "Keep")

    # Review: scrub the replay to the true first contact and correct the switch there
    target = touched[0] if touched[0] != switched else touched[0] + 1
    correct_in_review(page, replay.id, switched, target, session.client_id)
    shot(page, "mode-switch-corrected")
    (c,) = st.label_corrections(store, episode_id=replay.id)
    assert (c.switch_step, c.recorded_step, c.corrected_by) == (target, switched, session.client_id)
    assert c.corrected_at  # when, UTC
    # what a re-replay of a dataset variant copies (labels="copy"): the corrected step
    assert copied_switch(store, raw.id) == target
    assert [s.mode_label for s in st.get_steps(store, episode_id=replay.id)].index(
        "tactile"
    ) == switched  # the committed replay itself is unchanged


def test_a_switch_corrected_in_review_is_used_by_a_variants_re_replay(open_page, ui_studio):
    """Whatever the press timing: the operator presses Mode switch during a replay, moves
    the switch in Review on the scrubbed timeline, and a variants job re-replays the demo
    switching at the corrected step (a real job process)."""
    studio, service = ui_studio
    store = studio.store
    page, session = viser_client(service.app, open_page)
    click(page, "Take control")
    wait_text(page, "You hold control")
    raw = scripted_demo(page, store)
    speed = studio.rig.config.speed
    studio.rig.config = dataclasses.replace(studio.rig.config, speed=1.0)  # a person's pace
    try:
        tab(page, "Replay")
        choose(page, "Replay speed (twin)", "1x")
        click(page, "Refresh list")
        choose(page, "Raw demo", f"#{raw.id} ")
        click(page, "Start replay")
        wait_text(page, "count-in", timeout=30)

        def replayed(n: int) -> bool:
            rec = studio.rig.latest.recording
            return rec is not None and rec["kind"] == "replay" and rec["steps"] >= n

        # a few visual steps first (a press during the count-in lands on step 0: all tactile)
        wait_until(lambda: replayed(5), 60, "the replay's first steps")
        click(page, "Mode switch")
        wait_text(page, "Press landed at step", timeout=60)
        page.get_by_text(re.compile(r"Replay \d+: .* mode switch at step \d+")).filter(
            visible=True
        ).first.wait_for(timeout=120_000)
    finally:
        studio.rig.config = dataclasses.replace(studio.rig.config, speed=speed)
    click(page, "Keep")
    replay = st.list_episodes(store, kind="replay", parent_id=raw.id, limit=1).items[0]
    switched = st.effective_switch_step(store, episode_id=replay.id)
    assert switched is not None
    target = switched + 3 if switched + 3 < replay.step_count else max(0, switched - 3)

    correct_in_review(page, replay.id, switched, target, session.client_id)
    (c,) = st.label_corrections(store, episode_id=replay.id)
    assert (c.switch_step, c.recorded_step, c.corrected_by) == (target, switched, session.client_id)

    # the variants job (as POST /jobs starts it) re-replays from the corrected label
    st.create_dataset(store, name="corrected", episode_ids=[replay.id])
    job = studio.job_launchers["variants"](
        store, {"dataset": "corrected", "variant": "no_fm", "out": "corrected-nofm"}
    )
    deadline = time.monotonic() + 300
    while st.get_job(store, job_id=job.id).status not in ("succeeded", "failed", "cancelled"):
        assert time.monotonic() < deadline, "the variants job did not end"
        time.sleep(0.5)
    done = st.get_job(store, job_id=job.id)
    assert done.status == "succeeded", done.message
    again = [
        e
        for e in st.list_episodes(store, kind="replay", parent_id=raw.id, limit=10).items
        if e.id != replay.id
    ]
    assert len(again) == 1
    labels = [s.mode_label for s in st.get_steps(store, episode_id=again[0].id)]
    assert labels.index("tactile") == target  # switched where the correction says
    assert again[0].settings["label_source"] == "copy"
