"""Fixtures of the rig tests: a rig over the hardware fake or the twin, a real store file."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from backend import store as st
from backend.rig.rig import Rig, RigConfig
from tests.fakes.fake_panda import FakePanda


@pytest.fixture
def store(tmp_path: Path) -> Iterator[st.Store]:
    s = st.Store.open_in(tmp_path / "data")
    yield s
    s.close()


@pytest.fixture
def fake() -> FakePanda:
    return FakePanda()


@pytest.fixture
def fake_rig(fake: FakePanda, store: st.Store) -> Iterator[Rig]:
    """The hardware fake at 5x real time (50 Hz), images on, lease timeout 5 s."""
    rig = Rig(lambda: fake, RigConfig(speed=5.0, lease_ttl_s=5.0), store=store).start()
    yield rig
    rig.stop()


@pytest.fixture(scope="module")
def twin_rig() -> Iterator[Rig]:
    """The MuJoCo twin, rendering, at 4x real time; shared by a module's tests (no store)."""
    from backend.rig.twin_robot import TwinRobot

    rig = Rig(lambda: TwinRobot(render=True), RigConfig(speed=4.0, lease_ttl_s=5.0))
    rig.hub.add_watcher(lambda: True)  # a viewer watches: the rig renders every period
    rig.start()
    yield rig
    rig.stop()
