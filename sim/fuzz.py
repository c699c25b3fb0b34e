"""Fuzzing the twin: random and adversarial actions on every task, any exception a crash.

An episode resets a task at a seed and drives it for ``steps`` 10 Hz steps (or until the
task ends) with one strategy from :data:`STRATEGIES`:

- ``random``: uniform deltas within the caps, a random STS mode;
- ``caps``: every delta at the caps (translation and rotation), random directions;
- ``press``: at the cap toward a point 5 cm inside the task's handle or knob, so the
  carrot runs far into it and the finger hits it at speed;
- ``press_twist``: the same while turning at the rotation cap about the tool axis;
- ``toggle``: the STS mode flips every step while the finger presses at half the cap;
- ``garbage``: random deltas, with non-finite values, wrong shapes, text or huge values
  mixed in; the env must refuse the bad ones with ActionError (counted, not a crash).

A crash is any other exception from reset or step, or an observation that is not valid
(images of the wrong type or shape, non-finite poses or truth). ``sts-studio bench sim
--fuzz N`` runs N such episodes (:func:`fuzz`).
"""

from __future__ import annotations

import logging
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.contract import IMAGE_SHAPE, STS_MODES
from sim.env import StsEnv
from sim.errors import ActionError
from sim.tasks import TASKS
from sim.transforms import quat_to_mat
from sim.twin import Twin

log = logging.getLogger(__name__)

Strategy = Callable[[StsEnv, np.random.Generator, int], Any]


def _unit(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    v = rng.normal(size=n)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _toward_handle(env: StsEnv, rng: np.random.Generator, depth: float = 0.05) -> np.ndarray:
    """Unit tool-frame direction from the tool to ``depth`` m inside the handle."""
    twin = env.twin
    point, press = twin.doors.contact_point(env.spec.door)
    pos, quat = twin.tool_pose()
    v = quat_to_mat(quat).T @ (point + depth * press + rng.normal(0.0, 0.01, 3) - pos)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _caps(env: StsEnv) -> tuple[float, float]:
    c = env.twin.config
    return c.max_step_trans, c.max_step_rot


def random_action(env: StsEnv, rng: np.random.Generator, k: int) -> np.ndarray:
    t, r = _caps(env)
    a = np.empty(7)
    a[:3] = _unit(rng) * rng.uniform(0, t)
    a[3:6] = _unit(rng) * rng.uniform(0, r)
    a[6] = rng.uniform(-1, 1)
    return a


def caps_action(env: StsEnv, rng: np.random.Generator, k: int) -> np.ndarray:
    t, r = _caps(env)
    return np.concatenate([_unit(rng) * t, _unit(rng) * r, [rng.choice([-1.0, 1.0])]])


def press_action(env: StsEnv, rng: np.random.Generator, k: int) -> np.ndarray:
    t, r = _caps(env)
    return np.concatenate([_toward_handle(env, rng) * t, _unit(rng) * 0.3 * r, [1.0]])


def press_twist_action(env: StsEnv, rng: np.random.Generator, k: int) -> np.ndarray:
    t, r = _caps(env)
    turn = r if (k // 10) % 2 == 0 else -r
    return np.concatenate([_toward_handle(env, rng) * t, [0.0, 0.0, turn], [1.0]])


def toggle_action(env: StsEnv, rng: np.random.Generator, k: int) -> np.ndarray:
    t, r = _caps(env)
    mode = 1.0 if k % 2 else -1.0
    return np.concatenate([_toward_handle(env, rng) * 0.5 * t, _unit(rng) * 0.5 * r, [mode]])


def garbage_action(env: StsEnv, rng: np.random.Generator, k: int) -> Any:
    kind = rng.integers(6)
    a = random_action(env, rng, k)
    if kind == 0:
        a[rng.integers(7)] = rng.choice([np.nan, np.inf, -np.inf])
        return a
    if kind == 1:
        return a[: rng.integers(0, 6)]  # too short (6 values is a valid action)
    if kind == 2:
        return a * 1e9  # capped, not refused
    if kind == 3:
        return ["left", *a[1:]]  # not numbers
    return a


STRATEGIES: dict[str, Strategy] = {
    "random": random_action,
    "caps": caps_action,
    "press": press_action,
    "press_twist": press_twist_action,
    "toggle": toggle_action,
    "garbage": garbage_action,
}


@dataclass
class FuzzResult:
    """Counts over the episodes run; ``crashes`` one dict per crashed episode."""

    episodes: int = 0
    steps: int = 0
    refused: int = 0
    saturated_frames: int = 0
    crashes: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def crashes_per_1000(self) -> float:
        return 1000.0 * len(self.crashes) / max(self.episodes, 1)

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "steps": self.steps,
            "crashes": len(self.crashes),
            "crashes_per_1000_episodes": self.crashes_per_1000,
            "refused_actions": self.refused,
            "saturated_sts_frames": self.saturated_frames,
            "wall_s": round(self.wall_s, 1),
            "first_crashes": self.crashes[:10],
        }


def _check(obs: dict, truth: dict) -> None:
    """Raise AssertionError if an observation is not what a policy may be given."""
    for key in ("wrist_rgb", "sts_rgb"):
        if key in obs:
            img = obs[key]
            assert img.dtype == np.uint8 and img.shape == IMAGE_SHAPE, f"{key} {img.shape}"
    for key in ("tool_pos", "tool_quat", "rel_pose"):
        assert np.all(np.isfinite(obs[key])), f"non-finite {key}"
    assert np.all(np.isfinite(truth["wrench"])), "non-finite true contact wrench"


def _where(exc: BaseException) -> list[str]:
    """The innermost frames of the original error (under a TwinFailure, its cause)."""
    root = exc
    while root.__cause__ is not None:
        root = root.__cause__
    frames = traceback.extract_tb(root.__traceback__)[-3:]
    return [f"{f.filename}:{f.lineno} in {f.name}" for f in frames]


def fuzz_episode(
    env: StsEnv, seed: int, strategy: str, steps: int, result: FuzzResult
) -> dict[str, Any] | None:
    """Run one fuzz episode into ``result``; returns its crash record, or None."""
    act = STRATEGIES[strategy]
    rng = np.random.default_rng([seed, list(STRATEGIES).index(strategy)])
    k = -1
    try:
        obs, info = env.reset(seed=seed, options={"sts_mode": str(rng.choice(STS_MODES))})
        _check(obs, info["truth"])
        for k in range(steps):
            try:
                obs, _r, terminated, truncated, info = env.step(act(env, rng, k))
            except ActionError:
                if strategy != "garbage":
                    raise
                result.refused += 1
                continue
            result.steps += 1
            _check(obs, info["truth"])
            if env.render:
                result.saturated_frames += bool(env.twin.sts.ground_truth().get("saturated"))
            if terminated or truncated:
                break
    except Exception as exc:
        crash = {
            "task": env.spec.name,
            "seed": seed,
            "strategy": strategy,
            "step": k,
            "error": f"{type(exc).__name__}: {exc}",
            "where": _where(exc),
        }
        log.error("fuzz crash: %s", crash)
        result.crashes.append(crash)
        return crash
    finally:
        result.episodes += 1
    return None


def fuzz(
    episodes: int,
    steps: int = 30,
    seed: int = 0,
    twin: Twin | None = None,
    tasks: list[str] | None = None,
    strategies: list[str] | None = None,
    progress: Callable[[FuzzResult], None] | None = None,
) -> FuzzResult:
    """``episodes`` fuzz episodes over every task and strategy in turn (episode i: seed
    ``seed + i``), on one twin with images; ``progress`` is called after each episode."""
    tasks = tasks or list(TASKS)
    strategies = strategies or list(STRATEGIES)
    own = twin is None
    twin = twin if twin is not None else Twin()
    envs = {t: StsEnv(t, twin=twin) for t in tasks}
    result = FuzzResult()
    t0 = time.perf_counter()
    try:
        for i in range(episodes):
            strategy = strategies[i % len(strategies)]
            task = tasks[(i // len(strategies)) % len(tasks)]
            fuzz_episode(envs[task], seed + i, strategy, steps, result)
            if progress is not None:
                result.wall_s = time.perf_counter() - t0
                progress(result)
    finally:
        result.wall_s = time.perf_counter() - t0
        if own:
            twin.close()
    return result
