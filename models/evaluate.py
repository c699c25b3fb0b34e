"""Evaluate a policy on the twin: rollouts through a rig, each stored as a ``rollout`` episode.

Every rollout is the rig program :func:`models.rollout_program.rollout_program`, run on a
:class:`backend.workflows.headless.HeadlessRig` (the twin, ticked as fast as it goes), so a
batch evaluation records exactly what a live rollout in the studio records: F~ and the
STS contact flag as the rig measured them, the mode the policy chose, the applied action,
and the twin's ground truth beside them.

For each test seed: reset the task at that seed (the STS takes its tactile reference,
then starts in visual mode, or in the policy's fixed mode when it has no mode output),
then until the task's automatic check ends the episode (success, slam, slip) or 12 s
pass: observe, act, step. The episode ends ``success`` or ``failure`` with the twin's
reason; a ``max_steps`` cut ends it ``unknown``.

Three ways a rollout fails besides the check, each kept for review as an aborted episode:

- the policy's action is not finite or is over the per-step caps, or its target leaves
  the workspace: refused, the arm holds (a failure of the policy);
- the arm leaves the safety limits (a safety fault): the rig is recovered for the next
  seed (a failure of the policy);
- the twin itself fails (an exception while resetting, stepping or drawing,
  :class:`sim.errors.TwinFailure`): counted as a *twin* failure, apart from the policy's.

The evaluation goes on with the next seed after each of them.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from backend import store as st
from backend.rig.programs import ProgramCancelled
from backend.workflows.headless import EpisodeFailed, HeadlessRig
from models.errors import EvaluationCancelled
from models.policy import Policy
from models.rollout_program import rollout_program
from sim.physics_domain import draw_and_apply

log = logging.getLogger(__name__)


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


def rollout(
    rig: HeadlessRig,
    policy: Policy,
    task: str,
    seed: int,
    policy_id: int | None = None,
    max_steps: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    physics_seed: int | None = None,
) -> RolloutResult:
    """Run one episode on ``rig`` (recorded when the rig has a store). ``max_steps`` cuts it
    short (outcome ``unknown``; for quick checks, not for success rates). ``should_stop``
    is checked every step: the episode is then aborted and EvaluationCancelled raised.
    ``physics_seed`` draws the twin's uncertain physics for this episode (recorded in its
    settings; :func:`sim.physics_domain.draw_and_apply`); None keeps the twin's."""
    twin = getattr(rig.backend, "twin", None)
    physics = draw_and_apply(twin, physics_seed, seed) if twin is not None else None
    try:
        res = rig.run(
            rollout_program,
            policy,
            task,
            seed,
            policy_id=policy_id,
            max_steps=max_steps,
            physics=physics,
            should_stop=should_stop,
            name="rollout",
        )
    except EpisodeFailed as exc:
        reason = f"twin failure: {exc.reason.removeprefix('the twin failed: ')}"
        log.error(
            "seed %d: %s (after %d steps); episode aborted, going on", seed, reason, exc.steps
        )
        return RolloutResult(seed, False, reason, exc.steps, exc.episode_id, twin_failure=True)
    except ProgramCancelled:
        fault = rig.core.fault
        if fault is None:
            raise
        # the policy drove the arm out of the safety limits: its failure; the rig is
        # made ready for the next seed (on the twin nothing physical needs inspecting)
        ep = rig.core.recorder.last_aborted
        rig.core.recover()
        reason = f"safety fault: {fault['reason']}"
        log.warning("seed %d: %s; episode aborted", seed, reason)
        steps = 0 if ep is None else ep.steps
        return RolloutResult(seed, False, reason, steps, None if ep is None else ep.id)
    if res.cancelled:
        raise EvaluationCancelled(f"cancelled at step {res.steps} of seed {seed}")
    if res.aborted:
        log.warning("seed %d: %s; episode aborted", seed, res.reason)
    if res.outcome == "unknown":
        reason = f"stopped after {res.steps} steps (evaluation step limit)"
    else:
        reason = res.reason or res.outcome
    return RolloutResult(seed, res.outcome == "success", reason, res.steps, res.episode_id)


def evaluate(
    policy: Policy,
    task: str,
    seeds: Sequence[int],
    store: st.Store | None = None,
    policy_id: int | None = None,
    max_steps: int | None = None,
    rig: HeadlessRig | None = None,
    on_rollout: Callable[[RolloutResult], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    physics_seed: int | None = None,
) -> EvalSummary:
    """Roll ``policy`` out once per seed on ``task`` through one rig (``rig``, or a
    headless twin rig on ``store`` made here and closed after); ``physics_seed`` as in
    :func:`rollout`."""
    own = rig is None
    rig = rig if rig is not None else HeadlessRig(store=store)
    results = []
    try:
        for seed in seeds:
            r = rollout(rig, policy, task, seed, policy_id, max_steps, should_stop, physics_seed)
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
    except KeyboardInterrupt:
        rig.core.recorder.abort("interrupted")
        raise
    finally:
        if own:
            rig.close()
    return EvalSummary(task, results)
