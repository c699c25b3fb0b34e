"""Review tab: save matches as a dataset, export it from the form under it, and a second
export under the same name is refused in the form."""

from __future__ import annotations

import pytest
from test_ui_review import _failed_rollout
from ui_helpers import choose, click, fill, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = pytest.mark.browser


def test_a_saved_dataset_exports_as_lerobot_from_the_review_tab(open_page, ui_studio):
    studio = ui_studio[0]
    episode_id = _failed_rollout(studio.rig, studio.store)
    page = open_page()
    tab(page, "Review")
    choose(page, "Task", "GlassKnobOpen")
    fill(page, "Dataset name", "knob-rollouts")
    click(page, "Save matches as a dataset")
    wait_until(
        lambda: any(d.name == "knob-rollouts" for d in st.list_datasets(studio.store)),
        10,
        "dataset",
    )
    assert episode_id in st.get_dataset(studio.store, name="knob-rollouts").episode_ids
    page.get_by_text("Export a dataset").filter(visible=True).first.scroll_into_view_if_needed()
    choose(page, "Dataset to export", "knob-rollouts")  # the form offers the new dataset
    click(page, "Export dataset")
    out = studio.data_dir / "exports" / "knob-rollouts-lerobot"
    wait_until(lambda: (out / "meta" / "info.json").is_file(), 120, "the export folder")
    wait_text(page, "succeeded", timeout=30)
    wait_text(page, "knob-rollouts-lerobot", timeout=10)  # the form names what it wrote
    shot(page, "review-dataset-export")
    click(page, "Export dataset")
    wait_text(page, "already exists", timeout=10)
