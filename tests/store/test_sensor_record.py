"""Each twin episode records which simulated STS made its frames, and a dataset holds one.

The twin's default optics changed (narrow -> real-matched); a store can hold episodes of
both. A policy trained on a mix would learn two sensors as one, so the optics go into
each recorded episode's settings and a dataset of mixed optics is refused, naming them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from backend import store as st
from backend.store.errors import InvalidValue
from sim.sts.config import STS_OPTICS_ENV


def _stored(store: st.Store, optics: str | None) -> int:
    settings = {} if optics is None else {"sts_optics": optics}
    ep = st.begin_episode(store, kind="raw", task="FlatHandleOpen", seed=1, settings=settings)
    return st.finish_episode(store, episode_id=ep.id, outcome="success").id


def test_a_twin_demo_records_its_optics_and_a_mixed_dataset_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos

    monkeypatch.setenv(STS_OPTICS_ENV, "narrow")
    store = st.Store.open_in(tmp_path / "data")
    rig = HeadlessRig(store=store)
    try:
        (demo,) = collect_demos(rig, "FlatHandleOpen", [0])
        # an episode an API client records (not a program) names them too
        from backend.rig import commands

        started = commands.start_recording(
            rig.core, "an-evaluator", kind="rollout", task="FlatHandleOpen"
        )
        rig.core.recorder.abort("test over")
        assert st.get_episode(store, episode_id=started.id).settings == {"sts_optics": "narrow"}
    finally:
        rig.close()
    assert st.get_episode(store, episode_id=demo.episode_id).settings["sts_optics"] == "narrow"

    other = _stored(store, "real-matched")
    unknown = _stored(store, None)  # an older or a physical sensor's episode
    with pytest.raises(InvalidValue, match=r"different STS optics \(narrow: 1 .*real-matched: 1"):
        st.create_dataset(store, name="mixed", episode_ids=[demo.episode_id, other])
    assert [d.name for d in st.list_datasets(store)] == []  # nothing half made
    ok = st.create_dataset(store, name="one-sensor", episode_ids=[demo.episode_id, unknown])
    assert ok.episode_ids == [demo.episode_id, unknown]
    store.close()
