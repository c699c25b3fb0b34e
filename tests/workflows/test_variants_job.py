"""Dataset variants as a job: a real subprocess re-replays raw demos into a new dataset."""

from __future__ import annotations

import time

from backend import store as st
from backend.jobs import runner


def _wait(store, job_id, timeout=180.0):
    end = time.monotonic() + timeout
    while (job := st.get_job(store, job_id=job_id)).status in ("queued", "running"):
        assert time.monotonic() < end, job
        time.sleep(0.2)
    return job


def test_tactile_only_variant_job_replays_the_raw_demos_into_a_dataset(store, raw_demos):
    raw_id = raw_demos["GlassKnobClose"].episode_id
    st.create_dataset(store, name="knob-close-raw", episode_ids=[raw_id])
    job = runner.launch(
        store,
        "variants",
        {"dataset": "knob-close-raw", "variant": "tactile_only", "force_matching": False},
    )
    done = _wait(store, job.id)
    assert done.status == "succeeded", done.message
    assert done.result["dataset"] == "knob-close-raw-tactile_only" and done.progress == 1.0
    (replay_id,) = st.resolve_dataset(store, name="knob-close-raw-tactile_only")
    ep = st.get_episode(store, episode_id=replay_id)
    assert (
        ep.kind == "replay"
        and ep.parent_id == raw_id
        and ep.settings["mode_policy"] == "tactile_only"
    )
    assert {s.mode_label for s in st.get_steps(store, episode_id=replay_id)} == {"tactile"}


def test_a_variant_job_with_a_bad_config_says_what_is_valid(store):
    job = runner.launch(store, "variants", {"dataset": "knob-close-raw", "variant": "sideways"})
    done = _wait(store, job.id)
    assert done.status == "failed" and "no_fm, fm, tactile_only, visual_only" in done.message
