"""Evaluate a policy on the twin: rollouts at 10 Hz, each stored as a ``rollout`` episode.

For each test seed: reset the task at that seed (STS starting in visual mode, or in the
policy's fixed mode when it has no mode output), then until the task's automatic check ends
the episode (success, slam, slip) or 12 s pass: observe (wrist and STS images, relative
pose and the 5 previous ones), act, step. Steps are recorded as the rig records them: the
state after each 10 Hz period (pose, images, mode, ground truth) with the action applied in
it (the capped 6-DoF delta and the commanded mode); the episode ends ``success`` or ``failure`` with
the twin's reason. A non-finite action aborts the episode (kept for review) and counts as a
failure of the policy. A failure of the twin itself (an exception while resetting, stepping
or drawing: :class:`sim.errors.TwinFailure`) aborts that episode with the exception's text
as its reason, keeps the steps recorded so far, counts as a *twin* failure (apart from the
policy's) and the evaluation goes on with the next seed.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from backend import store as st
from models.errors import EvaluationCancelled
from models.observations import PREV_REL_POSES, REL_POSE, STS_RGB, WRIST_RGB
from models.policy import Policy
from models.poses import PoseHistory
from models.rollout_program import initial_mode, rollout_settings
from sim.contract import MODE_INDEX
from sim.env import StsEnv
from sim.errors import ActionError, SimError
from sim.physics_domain import draw_and_apply

log = logging.getLogger(__name__)
CONTROL_DT_S = 0.1


@dataclass(frozen=True)
class RolloutResult:
    """One evaluation episode: its seed, verdict, length and store id (None if not stored);
    ``twin_failure``: it ended because the twin failed, not the policy."""

    seed: int
    success: bool
    reason: str
    steps: int
    episode_id: int | None
    twin_failure: bool = False


@dataclass(frozen=True)
class EvalSummary:
    task: str
    rollouts: list[RolloutResult]

    @property
    def success_rate(self) -> float:
        """Successes over all rollouts (a twin failure counts as not a success)."""
        return sum(r.success for r in self.rollouts) / max(len(self.rollouts), 1)

    @property
    def twin_failures(self) -> int:
        return sum(r.twin_failure for r in self.rollouts)

    @property
    def policy_failures(self) -> int:
        return sum(not r.success and not r.twin_failure for r in self.rollouts)


def _pose(pos: np.ndarray, quat: np.ndarray) -> list[float]:
    return [float(x) for x in np.concatenate([pos, quat])]


def rollout(
    env: StsEnv,
    policy: Policy,
    seed: int,
    store: st.Store | None = None,
    policy_id: int | None = None,
    max_steps: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    physics_seed: int | None = None,
) -> RolloutResult:
    """Run one episode; record it in ``store`` when given. ``max_steps`` cuts it short
    (outcome ``unknown``; for quick checks, not for success rates). ``should_stop`` is
    checked every step: the episode is then aborted and EvaluationCancelled raised.
    ``physics_seed`` draws the twin's uncertain physics for this episode (recorded in its
    settings; :func:`sim.physics_domain.draw_and_apply`); None keeps the twin's."""
    physics = draw_and_apply(env.twin, physics_seed, seed)
    mode = initial_mode(policy)
    try:
        obs, _info = env.reset(seed=seed, options={"sts_mode": mode})
    except SimError as exc:  # the start pose could not be set up: no steps to keep
        episode_id = _begin(store, env, policy, seed, policy_id, None, None, physics)
        return _twin_failed(store, episode_id, seed, 0, exc)
    start = np.concatenate([obs["tool_pos"], obs["tool_quat"]])
    history = PoseHistory(start)
    episode_id = _begin(
        store,
        env,
        policy,
        seed,
        policy_id,
        list(start),
        [float(q) for q in env.twin.q()],
        physics,
    )
    limit = max_steps if max_steps is not None else 10**9
    steps = 0
    try:
        while True:
            if should_stop is not None and should_stop():
                raise EvaluationCancelled(f"cancelled at step {steps} of seed {seed}")
            rel, prev = history.observe(np.concatenate([obs["tool_pos"], obs["tool_quat"]]))
            inputs = {
                WRIST_RGB: obs.get("wrist_rgb"),
                STS_RGB: obs.get("sts_rgb"),
                REL_POSE: rel,
                PREV_REL_POSES: prev,
            }
            action = policy.act(inputs)
            obs, _r, terminated, truncated, info = env.step(action)
            if store is not None and episode_id is not None:
                applied = np.concatenate(
                    [info["applied_action"], action[MODE_INDEX : MODE_INDEX + 1]]
                )
                _record(store, episode_id, env, obs, applied, info["truth"], steps)
            steps += 1
            if terminated or truncated:
                outcome = info["outcome"]
                break
            if steps >= limit:
                outcome = None
                break
    except ActionError as exc:
        log.warning("seed %d: policy action refused (%s); episode aborted", seed, exc)
        if store is not None and episode_id is not None:
            st.abort_episode(store, episode_id=episode_id, reason=f"action refused: {exc}")
        return RolloutResult(seed, False, f"action refused: {exc}", steps, episode_id)
    except SimError as exc:
        return _twin_failed(store, episode_id, seed, steps, exc)
    except BaseException as exc:
        if store is not None and episode_id is not None:
            if isinstance(exc, EvaluationCancelled):
                why = "evaluation cancelled"
            elif isinstance(exc, Exception):
                why = f"evaluation failed: {type(exc).__name__}: {exc}"
            else:
                why = "interrupted"
            st.abort_episode(store, episode_id=episode_id, reason=why)
        raise
    if outcome is None:
        reason = f"stopped after {steps} steps (evaluation step limit)"
        success = False
        verdict = "unknown"
    else:
        success, reason = bool(outcome.success), outcome.reason
        verdict = "success" if success else "failure"
    if store is not None and episode_id is not None:
        st.finish_episode(
            store,
            episode_id=episode_id,
            outcome=verdict,
            failure_reason=reason if verdict == "failure" else None,
            notes="" if verdict == "failure" else reason,
        )
    return RolloutResult(seed, success, reason, steps, episode_id)


def _begin(
    store: st.Store | None,
    env: StsEnv,
    policy: Policy,
    seed: int,
    policy_id: int | None,
    start: list[float] | None,
    joints: list[float] | None,
    physics: dict | None,
) -> int | None:
    if store is None:
        return None
    return st.begin_episode(
        store,
        kind="rollout",
        task=env.spec.name,
        start_tool_pose=start,
        start_joints=joints,
        seed=int(seed),
        policy_id=policy_id,
        settings=rollout_settings(policy, **({"physics": physics} if physics else {})),
    ).id


def _twin_failed(
    store: st.Store | None, episode_id: int | None, seed: int, steps: int, exc: Exception
) -> RolloutResult:
    """Abort the rollout for a failure of the twin; the steps recorded so far stay."""
    reason = f"twin failure: {exc}"
    log.error("seed %d: %s (after %d steps); episode aborted, going on", seed, reason, steps)
    if store is not None and episode_id is not None:
        st.abort_episode(store, episode_id=episode_id, reason=reason)
    return RolloutResult(seed, False, reason, steps, episode_id, twin_failure=True)


def _record(
    store: st.Store,
    episode_id: int,
    env: StsEnv,
    obs: dict,
    action: np.ndarray,
    truth: dict,
    index: int,
) -> None:
    """Append step ``index`` as the rig does: the state after the period, the action of it."""
    images = {}
    if "wrist_rgb" in obs:
        images["wrist"] = obs["wrist_rgb"]
    if "sts_rgb" in obs:
        images["sts"] = obs["sts_rgb"]
    st.append_step(
        store,
        episode_id=episode_id,
        t=index * CONTROL_DT_S,
        measured_pose=_pose(obs["tool_pos"], obs["tool_quat"]),
        desired_pose=_pose(*env.twin.desired_pose()),
        action=[float(a) for a in action],
        joints=[float(q) for q in env.twin.q()],
        sts_mode=obs["sts_mode"],
        contact=bool(truth.get("handle_contact", False)),
        ground_truth={k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in truth.items()},
        images=images,
    )


def evaluate(
    policy: Policy,
    task: str,
    seeds: Sequence[int],
    store: st.Store | None = None,
    policy_id: int | None = None,
    max_steps: int | None = None,
    env: StsEnv | None = None,
    on_rollout: Callable[[RolloutResult], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    physics_seed: int | None = None,
) -> EvalSummary:
    """Roll ``policy`` out once per seed on ``task`` (one twin, this thread only);
    ``physics_seed`` as in :func:`rollout`."""
    own = env is None
    env = env if env is not None else StsEnv(task)
    results = []
    try:
        for seed in seeds:
            r = rollout(env, policy, seed, store, policy_id, max_steps, should_stop, physics_seed)
            log.info(
                "%s seed %d: %s (%s, %d steps)",
                task,
                seed,
                "success" if r.success else "failure",
                r.reason,
                r.steps,
            )
            results.append(r)
            if on_rollout is not None:
                on_rollout(r)
    finally:
        if own:
            env.close()
    return EvalSummary(task, results)
