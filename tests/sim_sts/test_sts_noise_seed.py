"""The twin's STS camera noise is seeded: another seed is another camera of the same model."""

from __future__ import annotations

import numpy as np

from sim.twin import Twin, TwinConfig


def _frame(noise_seed: int) -> np.ndarray:
    twin = Twin(TwinConfig(sts_noise_seed=noise_seed))
    try:
        twin.reset("GlassKnobOpen", 3)
        twin.set_sts_mode("tactile")
        return twin.render_sts()
    finally:
        twin.close()


def test_another_noise_seed_draws_other_noise_of_the_same_level() -> None:
    a, again, b = _frame(0), _frame(0), _frame(1)
    assert np.array_equal(a, again)
    diff = a.astype(np.int16) - b
    assert diff.any() and 0.3 < float(np.abs(diff).mean()) < 3.0  # noise, not another image
    assert abs(float(a.mean()) - float(b.mean())) < 0.2
