"""Reset means reset: one seed and one action sequence give the same episode in a fresh
env and in one that ran other episodes first (poses, truth and images, exactly)."""

from __future__ import annotations

import numpy as np
import pytest

from sim.env import StsEnv
from sim.tasks import TASKS
from sim.transforms import quat_to_mat
from sim.twin import Twin

SEED = 5
STEPS = 12


def _actions(env: StsEnv, rng: np.random.Generator, steps: int) -> list[np.ndarray]:
    """Toward the task's handle at the cap with some wobble, the STS mode toggling."""
    twin = env.twin
    point, press = twin.doors.contact_point(env.spec.door)
    pos, quat = twin.tool_pose()
    toward = quat_to_mat(quat).T @ (point + 0.03 * press - pos)
    toward *= 0.05 / np.linalg.norm(toward)
    out = []
    for k in range(steps):
        a = np.zeros(7)
        a[:3] = toward + rng.normal(0.0, 0.005, 3)
        a[3:6] = rng.normal(0.0, 0.02, 3)
        a[6] = 1.0 if k % 3 else -1.0
        out.append(a)
    return out


def _episode(env: StsEnv, seed: int, actions: list[np.ndarray] | None = None):
    """Everything the episode showed: observations, truth and the sensor's truth."""
    obs, info = env.reset(seed=seed)
    if actions is None:
        actions = _actions(env, np.random.default_rng(seed), STEPS)
    seen = [(obs, info["truth"], {})]
    for a in actions:
        obs, _r, _te, _tr, info = env.step(a)
        sts_truth = env.twin.sts.ground_truth()
        seen.append((obs, info["truth"], sts_truth))
    return actions, seen


def _same(a, b, where: str) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray):
        assert a.shape == b.shape and np.array_equal(a, b), f"{where} differs"
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    else:
        assert a == b or (a != a and b != b), f"{where}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def used_twin():
    twin = Twin()
    yield twin
    twin.close()


@pytest.mark.parametrize("task", list(TASKS))
def test_an_episode_does_not_depend_on_the_ones_before(used_twin, task):
    fresh = StsEnv(task)
    try:
        actions, first = _episode(fresh, SEED)
    finally:
        fresh.close()
    # other episodes first: another task pressed hard, this task at another seed
    other = next(t for t in TASKS if t != task)
    _episode(StsEnv(other, twin=used_twin), 11)
    env = StsEnv(task, twin=used_twin)
    _episode(env, SEED + 1)
    _, again = _episode(env, SEED, actions)
    assert any(s["contact"] for _o, s, _g in first), "the actions should reach the handle"
    for i, (a, b) in enumerate(zip(first, again, strict=True)):
        _same(a, b, f"step {i}")
