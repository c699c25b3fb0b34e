"""The STS frames a twin demo leaves in the store give back the F~ the rig read live.

Someone re-analysing a recorded episode (a new processing setting, ``sts analyze``, a
dataset built from the frames) must get the force the operator saw: the STS pipeline run
on the stored frames, from the first one on, agrees with the live F~ of every contact
step within 1 % of each axis' full scale (the live pipeline took its reference a few
frames before the recording began, hence not to the bit).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from backend import store as st
from backend.workflows.codec_bench import AXES, BenchCodecsConfig, live_wrench, wrench_error
from backend.workflows.codec_bench import measure as codec_measure

pytestmark = pytest.mark.slow


def test_f_tilde_from_stored_sts_frames_matches_the_live_reading(tmp_path: Path) -> None:
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos

    data = tmp_path / "data"
    store = st.Store.open_in(data)
    rig = HeadlessRig(store=store)
    try:
        (result,) = collect_demos(rig, "GlassKnobOpen", [0])
    finally:
        rig.close()
    assert result.outcome == "success", result
    steps = st.get_steps(store, episode_id=result.episode_id, images=True)
    store.close()
    tactile = [s for s in steps if s.sts_mode == "tactile"]
    contact = np.array([s.contact for s in tactile])
    assert contact.sum() >= 20, "the demo should press the knob for a while"
    live = np.array([s.wrench for s in tactile], float)
    assert np.abs(live[contact, 2]).max() > 0, "no normal reading in contact"

    recomputed = live_wrench([s.images["sts"] for s in tactile])

    err = wrench_error(recomputed, live, contact)
    for axis in AXES:
        assert err["mean_pct"][axis] <= 1.0, (axis, err)
        assert err["p95_pct"][axis] <= 1.0, (axis, err)

    # the codec bench on the same episode tells a lossless codec from a lossy one
    result = codec_measure(
        BenchCodecsConfig(episodes=[result.episode_id], only=["png-stored", "jpeg90"], data=data),
        tmp_path / "scratch",
    )
    rows = {(r["codec"], r["camera"]): r for r in result["rows"]}
    png, jpeg = rows["png-stored", "sts"], rows["jpeg90", "sts"]
    assert png["lossless"] and png["within_1pct"] and png["psnr_db"] == 100.0
    assert not jpeg["lossless"] and jpeg["kb_per_frame"] < png["kb_per_frame"]
    assert max(jpeg["fz_error"]["mean_pct"].values()) > 0
