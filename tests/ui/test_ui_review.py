"""The review panel shows the frames and plots of a failed rollout, first in the list."""

from __future__ import annotations

import numpy as np
import pytest
from ui_helpers import click, field, fill, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = pytest.mark.browser


def _failed_rollout(rig, store) -> int:
    """A rollout recorded on the rig by an API-style client, judged a failure."""
    client = "test-evaluator"
    token = rig.lease.acquire(client).token
    try:
        rig.reset("GlassKnobOpen", 3, token=token)
        ep = rig.start_recording(token=token, kind="rollout", task="GlassKnobOpen", seed=3)
        for _ in range(8):
            rig.apply_action(np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0]), token=token)
            rig.wait_ticks(1)
        rig.stop_recording(token=token, outcome="failure", failure_reason="door not opened")
    finally:
        rig.lease.release(token)
    return ep.id


def test_review_shows_failed_rollout_frames_and_plots(open_page, ui_studio):
    studio = ui_studio[0]
    episode_id = _failed_rollout(studio.rig, studio.store)
    page = open_page()
    tab(page, "Review")
    click(page, "Search (failed first)")
    wait_text(page, f"Episode {episode_id}", timeout=10)  # failed first: opened at once
    wait_text(page, "door not opened", timeout=5)
    wait_text(page, "twin STS optics real-matched", timeout=5)  # which sensor drew it
    for title in ("F~", "tool position (m)", "action translation (m)", "mode and contact"):
        wait_text(page, title, timeout=5)
    slider = page.get_by_role("slider").filter(visible=True).first
    slider.focus()
    for _ in range(4):
        slider.press("ArrowRight")
    wait_text(page, "step 4 ", timeout=10)
    wait_text(page, "true contact", timeout=5)
    images = page.locator("img").filter(visible=True)
    assert images.count() >= 4  # live wrist + STS, review wrist + STS
    shot(page, "review-failed-rollout")
    page.get_by_text("mode and contact").filter(visible=True).first.scroll_into_view_if_needed()
    shot(page, "review-failed-rollout-plots")

    # label it, flag it, delete with a reason, restore, export
    fill(page, "Notes", "finger slid off the knob")
    field(page, "Flag for review").check()
    click(page, "Save labels")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).review, 10, "review flag"
    )
    ep = st.get_episode(studio.store, episode_id=episode_id)
    assert ep.notes == "finger slid off the knob" and ep.outcome == "failure"

    # labels: add two, then remove one; the store and the search by label follow
    fill(page, "Labels", "slipped, knob-wobble")
    click(page, "Save labels")
    wait_until(
        lambda: (
            sorted(st.get_episode(studio.store, episode_id=episode_id).labels)
            == ["knob-wobble", "slipped"]
        ),
        10,
        "two labels",
    )
    fill(page, "Labels", "slipped")
    click(page, "Save labels")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).labels == ["slipped"],
        10,
        "one label left",
    )
    wait_text(page, "labels slipped", timeout=10)  # the episode's heading line follows
    page.get_by_text("Delete / restore / export").click()
    fill(page, "Delete reason", "bad start pose")
    click(page, "Delete (soft)")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).status == "deleted", 10, "del"
    )
    click(page, "Restore")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).status == "complete", 10, "res"
    )
    # exact: the dataset export form below has an "Export dataset" button
    page.get_by_role("button", name="Export", exact=True).filter(visible=True).first.click()
    wait_text(page, "exported to", timeout=20)
    assert (studio.data_dir / "exports" / f"episode-{episode_id:06d}").is_dir()

    # purge: deleted again, the first press only asks, the second removes its steps and
    # frames for good; the opened episode then says so
    fill(page, "Delete reason", "bad start pose")
    click(page, "Delete (soft)")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).status == "deleted", 10, "del"
    )
    click(page, "Purge (free disk)")
    wait_text(page, "Press Purge again", timeout=10)
    assert st.get_episode(studio.store, episode_id=episode_id).purged_at is None
    click(page, "Purge (free disk)")
    wait_until(
        lambda: st.get_episode(studio.store, episode_id=episode_id).purged_at is not None,
        10,
        "purged",
    )
    wait_text(page, "its steps and frames were removed", timeout=10)
    with pytest.raises(st.EpisodePurged):
        st.get_steps(studio.store, episode_id=episode_id)
    removed = page.get_by_text("its steps and frames were removed").filter(visible=True).first
    removed.scroll_into_view_if_needed()
    shot(page, "review-purged")


def test_review_backs_the_store_up_and_every_browser_sees_it(open_page, ui_studio):
    """Store file (disk): the store's size and the data folder's; "Back up now" writes a
    whole copy into <data>/backups while the studio runs, and a second browser watching
    the same folder is told of it."""
    studio = ui_studio[0]
    _failed_rollout(studio.rig, studio.store)  # something to back up, run alone too
    backups = studio.data_dir / st.BACKUPS_FOLDER
    before = set(backups.glob("*.db")) if backups.is_dir() else set()
    page, watcher = open_page(), open_page()
    for p in (page, watcher):
        tab(p, "Review")
        p.get_by_text("Store file (disk)").filter(visible=True).first.click()
        wait_text(p, "free pages that new recordings reuse", timeout=20)
    wait_text(watcher, "no backups yet" if not before else "newest", timeout=10)
    click(page, "Back up now")
    wait_text(page, "Backed up", timeout=60)  # the toast
    (new,) = set(backups.glob("*.db")) - before
    assert new.name.startswith("studio-")
    copy = st.Store.open(new)  # a whole store: it opens and holds the episodes
    try:
        total = st.list_episodes(studio.store, include_deleted=True).total
        assert st.list_episodes(copy, include_deleted=True).total == total > 0
    finally:
        copy.close()
    for p in (page, watcher):  # both panels name the newest backup
        wait_text(p, new.stem, timeout=20)
    page.get_by_role("button", name="Back up now").filter(
        visible=True
    ).first.scroll_into_view_if_needed()
    shot(page, "review-store-backup")
