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
    config = {"dataset": "knob-close-raw", "variant": "tactile_only", "force_matching": False}
    # a plain replay slips off the knob (as on the real rig): nothing to make a dataset of
    done = _wait(store, runner.launch(store, "variants", config).id)
    assert done.status == "succeeded", done.message
    assert done.result["dataset"] is None and done.result["succeeded"] == 0
    assert "0/1 tactile_only replays succeeded" in done.message
    # ... unless the failed replays are kept, as the paper's no-FM data keeps them
    config |= {"keep_failed": True, "out": "knob-close-kept"}
    done = _wait(store, runner.launch(store, "variants", config).id)
    assert done.status == "succeeded", done.message
    assert done.result["dataset"] == "knob-close-kept" and done.progress == 1.0
    (replay_id,) = st.resolve_dataset(store, name="knob-close-kept")
    ep = st.get_episode(store, episode_id=replay_id)
    assert (
        ep.kind == "replay"
        and ep.parent_id == raw_id
        and ep.outcome == "failure"
        and ep.settings["mode_policy"] == "tactile_only"
    )
    assert {s.mode_label for s in st.get_steps(store, episode_id=replay_id)} == {"tactile"}
    assert "1 failed kept" in st.get_dataset(store, name="knob-close-kept").description


def test_a_variant_job_with_a_bad_config_says_what_is_valid(store):
    job = runner.launch(store, "variants", {"dataset": "knob-close-raw", "variant": "sideways"})
    done = _wait(store, job.id)
    assert done.status == "failed" and "no_fm, fm, tactile_only, visual_only" in done.message
