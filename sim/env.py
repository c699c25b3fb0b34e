"""A Gymnasium-style environment over the twin, for scripts and policy evaluation.

    env = StsEnv("GlassKnobOpen")
    obs, info = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step(action)

An action is (7,): a tool-frame delta (dx, dy, dz in m; rotation vector in rad),
capped per step (0.05 m and 0.08 rad), then the STS mode (> 0 tactile, <= 0
visual); layout and caps are :mod:`sim.contract`'s. Observations are a dict: ``wrist_rgb`` and ``sts_rgb`` (120, 212, 3) uint8,
``tool_pos`` (3,) m and ``tool_quat`` (4,) wxyz (world), ``rel_pose`` (7,) float32 the
tool pose relative to the episode's start (:func:`sim.transforms.relative_pose`), and
``sts_mode``. Ground truth goes in ``info["truth"]``, never in the observation.
Reward is 1 on the step the task succeeds, else 0. ``reset(seed=s)`` gives the same
episode for the same ``s`` and actions whatever the env ran before; a failure of the
twin itself raises :class:`sim.errors.TwinFailure` (a refused action ActionError).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.contract import ACTION_DELTA_DIM, ACTION_DIM, MODE_INDEX, mode_of
from sim.errors import ActionError, twin_call
from sim.tasks import MAX_STEPS, EpisodeJudge, Outcome, get_task
from sim.transforms import relative_pose
from sim.twin import Twin, TwinConfig


class StsEnv:
    """One task on one twin. ``render=False`` skips images (faster, for physics tests)."""

    def __init__(self, task: str, twin: Twin | None = None, render: bool = True) -> None:
        self.spec = get_task(task)
        self.twin = twin if twin is not None else Twin(TwinConfig())
        self.render = render
        self._judge = EpisodeJudge(self.spec)
        self._start: tuple[np.ndarray, np.ndarray] | None = None
        self.outcome = Outcome(False, False, "")

    @twin_call
    def reset(self, *, seed: int, options: dict | None = None) -> tuple[dict, dict]:
        self.twin.reset(self.spec.name, seed)
        mode = (options or {}).get("sts_mode", "visual")
        self.twin.set_sts_mode(mode)
        self._start = self.twin.tool_pose()
        self._judge = EpisodeJudge(self.spec)
        self.outcome = Outcome(False, False, "")
        return self._observe(), {"truth": self.twin.ground_truth(), "start_q": self.twin.q()}

    @twin_call
    def step(self, action) -> tuple[dict, float, bool, bool, dict]:
        try:
            a = np.asarray(action, float)
        except (TypeError, ValueError):
            raise ActionError(
                f"action must be 6 or 7 numbers (6-DoF tool delta [+ mode]), got {action!r}"
            ) from None
        if a.shape not in ((ACTION_DELTA_DIM,), (ACTION_DIM,)):
            raise ActionError(
                f"action must have 6 or 7 values (6-DoF tool delta [+ mode]), got shape {a.shape}"
            )
        applied = self.twin.apply_action(a[:ACTION_DELTA_DIM])
        if a.shape == (ACTION_DIM,):
            self.twin.set_sts_mode(mode_of(a[MODE_INDEX]))
        self.twin.step_control()
        truth = self.twin.ground_truth()
        n = len(self._judge.history) + 1
        self.outcome = self._judge.add(truth, final=n >= MAX_STEPS)
        terminated = self.outcome.done and n < MAX_STEPS
        truncated = n >= MAX_STEPS
        reward = 1.0 if (self.outcome.done and self.outcome.success) else 0.0
        info: dict[str, Any] = {"truth": truth, "applied_action": applied, "outcome": self.outcome}
        return self._observe(), reward, terminated, truncated, info

    def _observe(self) -> dict:
        pos, quat = self.twin.tool_pose()
        assert self._start is not None
        obs = {
            "tool_pos": pos,
            "tool_quat": quat,
            "rel_pose": relative_pose(np.concatenate(self._start), np.concatenate([pos, quat])),
            "sts_mode": self.twin.sts_mode,
        }
        if self.render:
            obs["wrist_rgb"] = self.twin.render_wrist()
            obs["sts_rgb"] = self.twin.render_sts()
        return obs

    def close(self) -> None:
        self.twin.close()
