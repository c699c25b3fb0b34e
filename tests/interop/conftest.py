"""Fixtures of the interop tests: a real store file with episodes the MuJoCo twin recorded.

Two scripted raw demos of GlassKnobOpen and one replay of the first (no force matching,
mode switch at first contact), made once per test session; dataset ``demos`` holds all
three (the replay after its raw demo).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from backend import store as st

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


@pytest.fixture(scope="session")
def twin_data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A data folder whose store holds dataset ``demos`` (2 raw demos + 1 replay), closed."""
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos, replay_dataset

    data = tmp_path_factory.mktemp("twin-data")
    store = st.Store.open_in(data)
    rig = HeadlessRig(store=store)
    try:
        raws = collect_demos(rig, "GlassKnobOpen", [3, 4])
        ((_, replay),) = replay_dataset(
            rig, store, [raws[0].episode_id], fm=False, labels="first_contact"
        )
    finally:
        rig.close()
    ids = [raws[0].episode_id, raws[1].episode_id, replay.episode_id]
    st.create_dataset(store, name="demos", episode_ids=ids, description="two demos and a replay")
    store.close()
    return data


@pytest.fixture
def store(twin_data: Path):
    s = st.Store.open_in(twin_data)
    yield s
    s.close()


@pytest.fixture
def fresh_store(tmp_path: Path):
    s = st.Store.open_in(tmp_path / "fresh")
    yield s
    s.close()
