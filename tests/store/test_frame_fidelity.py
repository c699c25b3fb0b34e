"""The STS frames a twin demo leaves in the store give back the F~ the rig read live.

Someone re-analysing a recorded episode (a new processing setting, the Review tab's
deformation statistics, a dataset built from the frames) must get the force the operator
saw. The live pipeline took its reference a few frames before the recording began, so the
episode records that reference at its first tactile step (and wherever the tracking
restarted): the STS pipeline run on the stored frames from those gives back the live F~
of every step to the bit. Run from the first stored frame instead (what an episode
without references allows), it differed by up to 4 % of full scale on some seeds.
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
    from backend.workflows.service import collect_demos, replay_dataset

    data = tmp_path / "data"
    store = st.Store.open_in(data)
    rig = HeadlessRig(store=store)
    try:
        (result,) = collect_demos(rig, "GlassKnobOpen", [0])
        # a plain replay that switches visual -> tactile at the demo's first contact
        ((_raw, replayed),) = replay_dataset(
            rig, store, [result.episode_id], fm=False, labels="first_contact"
        )
    finally:
        rig.close()
    _replay_reads_back_exactly(store, replayed.episode_id)
    assert result.outcome == "success", result
    steps = st.get_steps(store, episode_id=result.episode_id, images=True)
    store.close()
    tactile = [s for s in steps if s.sts_mode == "tactile"]
    contact = np.array([s.contact for s in tactile])
    assert contact.sum() >= 20, "the demo should press the knob for a while"
    live = np.array([s.wrench for s in tactile], float)
    assert np.abs(live[contact, 2]).max() > 0, "no normal reading in contact"

    references = [s.sts_reference for s in tactile]
    assert references[0] is not None and len(references[0]) >= 50  # the live reference
    assert all(r is None for r in references[1:])  # the tracking went on throughout
    recomputed = live_wrench([s.images["sts"] for s in tactile], references)
    assert np.array_equal(recomputed, live)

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


def _replay_reads_back_exactly(store: st.Store, episode_id: int) -> None:
    steps = st.get_steps(store, episode_id=episode_id, images=True, cameras=("sts",))
    modes = [s.sts_mode for s in steps]
    assert modes[0] == "visual" and "tactile" in modes, modes
    tactile = [s for s in steps if s.sts_mode == "tactile"]
    first = modes.index("tactile")
    # the switch restarted the tracking: its first tactile step says from what
    assert steps[first].sts_reference is not None
    assert all(s.sts_reference is None for s in steps[first + 1 :])
    live = np.array([s.wrench for s in tactile], float)
    recomputed = live_wrench([s.images["sts"] for s in tactile], [s.sts_reference for s in tactile])
    assert np.array_equal(recomputed, live)


def test_the_codec_bench_reads_codecs_against_a_second_draw_of_the_camera_noise(
    tmp_path: Path,
) -> None:
    result = codec_measure(BenchCodecsConfig(demos=1, only=["png-stored"]), tmp_path / "scratch")
    rows = {(r["codec"], r["camera"]): r for r in result["rows"]}
    ref = rows["noise-redraw (reference)", "sts"]  # the demo taught again, other noise
    assert ref["reference"] and result["rows"][0] is ref
    # the camera's noise alone moves F~, where lossless frames give it back exactly
    assert max(ref["fz_error"]["mean_pct"].values()) > 0.1
    assert max(rows["png-stored", "sts"]["fz_error"]["p95_pct"].values()) == 0.0
    without = codec_measure(
        BenchCodecsConfig(demos=1, only=["png-stored"], redraw=False), tmp_path / "scratch2"
    )
    assert all(not r.get("reference") for r in without["rows"])
