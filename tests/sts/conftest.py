"""Fixtures of the STS pipeline tests: the synthetic sensors of tests/fakes."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # so ``tests.fakes`` imports however pytest is started
    sys.path.insert(0, str(ROOT))

from tests.fakes.sts_images import FakeSts, RealLikeSts  # noqa: E402

#: Offset of the synthetic sensors' noise seeds (run with other values to check robustness).
SEED = int(os.environ.get("STS_TEST_SEED", "0"))


@pytest.fixture
def sensor() -> FakeSts:
    """The simulated 212 x 120 sensor's stand-in, seeded."""
    return FakeSts(seed=1 + SEED)


@pytest.fixture
def real_sensor() -> RealLikeSts:
    """A 160 x 120 warped, dimmer, glaring "real" recording's stand-in."""
    return RealLikeSts(seed=2 + SEED)
