"""The Experiments tab runs a preset as a real experiment job and follows it: the grid's
cells with their status, the results with the FM comparison and the figures once it is
done, and a cell's rollout opened in Review."""

from __future__ import annotations

import pytest
from ui_helpers import choose, click, shot, tab, wait_text, wait_until

from backend import store as st

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_the_experiments_tab_runs_a_preset_and_shows_its_results(open_page, ui_studio):
    from models.experiments.run import cell_jobs, experiment_jobs

    studio = ui_studio[0]
    page = open_page()
    tab(page, "Experiments")
    wait_text(page, "Run a preset", timeout=30)
    page.get_by_text("Run a preset").click()
    choose(page, "Preset", "smoke")
    click(page, "Run experiment")
    wait_until(lambda: experiment_jobs(studio.store, "smoke"), 30, "the experiment job")
    (run,) = experiment_jobs(studio.store, "smoke")
    assert run.config["spec"]["name"] == "smoke" and run.config["executor"] == "local"
    wait_text(page, "smoke", timeout=30)
    wait_until(
        lambda: st.get_job(studio.store, job_id=run.id).status in ("succeeded", "failed"),
        600,
        "the smoke experiment to end",
    )
    assert st.get_job(studio.store, job_id=run.id).status == "succeeded"
    wait_text(page, "2/2 cells succeeded", timeout=30)
    wait_text(page, "FM − no-FM", timeout=30)  # the results, once no cell runs
    wait_until(lambda: page.locator("img").count() >= 2, 30, "the success and timing figures")
    shot(page, "experiments")
    jobs = cell_jobs(studio.store, "smoke")
    rollout = next(iter(jobs.values())).result["rollouts"][0]["episode_id"]
    choose(page, "Rollout", f"#{rollout} ")
    click(page, "Open in Review")
    tab(page, "Review")
    wait_text(page, f"Episode {rollout}", timeout=30)
    assert st.get_episode(studio.store, episode_id=rollout).kind == "rollout"
