from __future__ import annotations

import pytest

from backend import store as st
from backend.workflows.calibration_run import CalibrationRunConfig, calibration_program
from backend.workflows.headless import HeadlessRig
from backend.workflows.service import collect_demos


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    s = st.Store.open_in(tmp_path_factory.mktemp("data"))
    yield s
    s.close()


@pytest.fixture(scope="module")
def rig(store):
    r = HeadlessRig(store=store)
    yield r
    r.close()


@pytest.fixture(scope="module")
def calibration_run(rig):
    """A shortened calibration (2 presses, 1 shear set, 1 twist set) on the twin."""
    return rig.run(calibration_program, CalibrationRunConfig(presses=2, shear_sets=1, twist_sets=1))


@pytest.fixture(scope="module")
def raw_demos(rig):
    """One scripted raw demo of each glass-knob task, recorded in the store."""
    return {task: collect_demos(rig, task, [3])[0] for task in ("GlassKnobOpen", "GlassKnobClose")}
