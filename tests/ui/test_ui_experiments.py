"""The Experiments tab follows a real experiment run: the grid's cells with their status,
the results with the FM comparison and the figures once it is done, and a cell's rollout
opened in Review."""

from __future__ import annotations

import pytest
from ui_helpers import choose, click, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_the_experiments_tab_shows_the_grid_results_and_rollouts(open_page, ui_studio):
    from models.experiments.run import run_experiment
    from models.experiments.spec import preset

    studio = ui_studio[0]
    page = open_page()  # open before the run: the tab must pick the experiment up
    report = run_experiment(studio.store, studio.data_dir, preset("smoke"), say=lambda _m: None)
    assert report["succeeded"] == 2
    tab(page, "Experiments")
    click(page, "Refresh experiments")
    choose(page, "Experiment", "smoke")
    wait_text(page, "2/2 cells succeeded", timeout=30)
    wait_text(page, "FM − no-FM", timeout=30)  # the results, once no cell runs
    wait_until(lambda: page.locator("img").count() >= 2, 30, "the success and timing figures")
    shot(page, "experiments")
    rollout = report["cells"][0]["rollout_episodes"][0]
    choose(page, "Rollout", f"#{rollout} ")
    click(page, "Open in Review")
    tab(page, "Review")
    wait_text(page, f"Episode {rollout}", timeout=30)
    ep = st.get_episode(studio.store, episode_id=rollout)
    assert ep.kind == "rollout"
