from __future__ import annotations

import pytest

from sim.demonstrator import ScriptedDemonstrator
from sim.twin import Twin


@pytest.fixture(scope="module")
def twin() -> Twin:
    t = Twin()
    yield t
    t.close()


@pytest.fixture(scope="module")
def demos(twin: Twin) -> dict:
    """One scripted demo per task (seed 1), shared by the tests of a module."""
    from sim.tasks import TASKS

    d = ScriptedDemonstrator(twin)
    return {name: d.run(name, 1) for name in TASKS}
