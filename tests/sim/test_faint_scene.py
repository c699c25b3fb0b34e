"""The scene a tactile frame shows faintly: a blurred one is rendered at a lower
resolution and looks the same; a sharp one stays full resolution; a still one is not
rendered again."""

from __future__ import annotations

import numpy as np

import sim.sts.simulator as simulator
from sim.twin import Twin, TwinConfig


def _tactile(twin: Twin) -> np.ndarray:
    twin.sts.reset(seed=0)  # the same image noise for every frame compared
    return twin.sts.render(twin.data, "tactile").astype(int)


def test_a_blurred_faint_scene_renders_at_half_resolution_and_looks_the_same(monkeypatch):
    twin = Twin(TwinConfig(sts_optics="real-matched"))  # its faint scene is blurred 4 px
    try:
        twin.reset("GlassKnobOpen", 3)
        view = twin.sts.view
        assert view is not None
        low = _tactile(twin)
        assert view._size == (106, 60)  # half of 212 x 120
        with monkeypatch.context() as m:
            m.setattr(simulator, "blurred_scale", lambda sigma: 1.0)
            view.invalidate()
            full = _tactile(twin)
        assert view._size == (212, 120)
        diff = np.abs(low - full)
        assert diff.mean() < 0.1 and diff.max() <= 3, (diff.mean(), diff.max())
        # the faint scene is really there: without it the frame differs by more
        monkeypatch.setattr(twin.sts, "_faint_scene", lambda data: np.zeros_like(low, np.uint8))
        assert np.abs(_tactile(twin) - full).mean() > 10 * diff.mean()
    finally:
        twin.close()


def test_a_sharp_faint_scene_stays_full_resolution_and_a_still_one_is_not_rendered_again():
    twin = Twin(TwinConfig(sts_optics="narrow"))  # its faint scene is sharp
    try:
        twin.reset("FlatHandleOpen", 2)
        view = twin.sts.view
        assert view is not None
        first = _tactile(twin)
        assert view._size == (212, 120)
        renders = view.renders
        for _ in range(3):
            assert np.array_equal(_tactile(twin), first)  # same noise, same scene
        assert view.renders == renders
    finally:
        twin.close()
