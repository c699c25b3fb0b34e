"""Review tab: save matches as a dataset, export it from the form under it, and a second
export under the same name is refused in the form."""

from __future__ import annotations

import numpy as np
import pytest
from ui_helpers import choose, click, fill, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = pytest.mark.browser


def _rollout(rig) -> int:
    client = "test-exporter"
    rig.lease.acquire(client)
    try:
        rig.reset("GlassKnobClose", 5, client=client)
        ep = rig.start_recording(client=client, kind="rollout", task="GlassKnobClose", seed=5)
        for _ in range(6):
            rig.apply_action(np.array([0.0, 0.0, 0.005, 0.0, 0.0, 0.0]), client=client)
            rig.wait_ticks(1)
        rig.stop_recording(client=client, outcome="failure", failure_reason="export test")
    finally:
        rig.lease.release(client)
    return ep.id


def test_a_saved_dataset_exports_as_lerobot_from_the_review_tab(open_page, ui_studio):
    studio = ui_studio[0]
    episode_id = _rollout(studio.rig)
    page = open_page()
    tab(page, "Review")
    choose(page, "Task", "GlassKnobClose")
    fill(page, "Dataset name", "close-rollouts")
    click(page, "Save matches as a dataset")
    wait_until(
        lambda: any(d.name == "close-rollouts" for d in st.list_datasets(studio.store)),
        10,
        "dataset",
    )
    assert episode_id in st.get_dataset(studio.store, name="close-rollouts").episode_ids
    page.get_by_text("Export a dataset").filter(visible=True).first.scroll_into_view_if_needed()
    choose(page, "Dataset to export", "close-rollouts")  # the form offers the new dataset
    click(page, "Export dataset")
    wait_text(page, "exported", timeout=120)
    out = studio.data_dir / "exports" / "close-rollouts-lerobot"
    assert (out / "meta" / "info.json").is_file()
    shot(page, "review-dataset-export")
    click(page, "Export dataset")
    wait_text(page, "already exists", timeout=10)
