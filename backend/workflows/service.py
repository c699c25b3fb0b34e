"""The workflows as functions of a store and a request: what the CLI, the rig programs
offered over HTTP, the jobs and the experiment all call (DESIGN.md sections 1, 6).

Headless runs go through :class:`backend.workflows.headless.HeadlessRig`: an episode the
twin fails is aborted with the error and kept (outcome ``aborted``, counted as
``twin_failures``) and the run goes on with the next one. The surfaces only parse their
input into a request (:mod:`backend.workflows.requests`) and show the result.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from backend import store as st
from backend.workflows.requests import (
    CalibrateRequest,
    CollectRequest,
    ReplayDatasetRequest,
    ScriptedDemoRequest,
    VariantsRequest,
)
from sim.configs import ConfigError

log = logging.getLogger(__name__)


# ---------------------------------------------------------------- look-ups
def matching_calibration(store: st.Store, force_matching: bool) -> tuple[Any, int | None]:
    """(fitted :class:`backend.workflows.calibration_fit.Calibration`, its id) of the active
    calibration when ``force_matching``, else (None, None);
    :class:`backend.store.NoActiveCalibration` when force matching has none to use."""
    from backend.workflows.calibration_fit import Calibration

    if not force_matching:
        return None, None
    record = st.require_active_calibration(store)
    return Calibration.from_dict(record.params), record.id


def copied_switch(store: st.Store, raw_id: int) -> int:
    """The switch step of the newest replay of raw demo ``raw_id`` that switched (as
    corrected in Review, if it was); ConfigError when there is none."""
    page = st.list_episodes(store, kind="replay", parent_id=raw_id, order="newest", limit=50)
    for ep in page.items:
        step = st.effective_switch_step(store, episode_id=ep.id)
        if step is not None:
            return step
    raise ConfigError(
        f"label source 'copy': raw demo {raw_id} has no earlier replay with a mode switch"
    )


# ---------------------------------------------------------------- collect
def collect_demos(
    rig, task: str, seeds: Iterable[int], skill_noise: float = 0.3, physics_seed: int | None = None
) -> list:
    """Teach one scripted raw demo per seed on the twin; returns the TeachResults (outcome
    ``aborted`` for a demo the twin failed).

    physics_seed: None keeps the twin's physics; a number draws the uncertain physics
    (:func:`sim.physics_domain.draw`) per demo from (physics_seed, demo seed), applies it
    and records it in the episode's settings (``physics``: ``{"seed", "values"}``).
    """
    from backend.workflows.headless import EpisodeFailed
    from backend.workflows.teach import ScriptedHand, TeachResult, TeachSettings, teach_program
    from sim import physics_domain
    from sim.demonstrator import DemoConfig
    from sim.errors import SimError

    results = []
    for seed in seeds:
        try:
            physics = physics_domain.draw_and_apply(rig.backend.twin, physics_seed, seed)
            teach = TeachSettings(physics=physics)
            rig.backend.reset_task(task, seed)
            hand = ScriptedHand(rig.backend.twin, task, seed, DemoConfig(skill_noise=skill_noise))
            results.append(rig.run(teach_program, task, seed=seed, hand=hand, settings=teach))
        except EpisodeFailed as exc:
            results.append(TeachResult(exc.episode_id, exc.steps, "aborted", exc.reason))
        except SimError as exc:  # the reset before the program
            results.append(TeachResult(None, 0, "aborted", f"the twin failed: {exc}"))
    return results


def twin_failures(results) -> int:
    """How many of the results (TeachResult, ReplayResult) the twin failed."""
    return sum(r.outcome == "aborted" for r in results)


@dataclass
class Collected:
    """What :func:`collect` did: the demos' results and the dataset (None: no usable demo)."""

    results: list
    dataset: str | None
    episodes: list[int] = field(default_factory=list)

    @property
    def success(self) -> int:
        return sum(r.outcome == "success" for r in self.results)


def collect(store: st.Store, request: CollectRequest) -> Collected:
    """Teach ``request.demos`` scripted demos on a headless twin and store the usable ones
    (the successes, or all with ``keep_failed``) as dataset ``request.dataset_name``."""
    from backend.workflows.headless import HeadlessRig

    rig = HeadlessRig(store=store)
    try:
        results = collect_demos(
            rig,
            request.task,
            range(request.seed, request.seed + request.demos),
            request.skill_noise,
            physics_seed=request.physics_seed,
        )
    finally:
        rig.close()
    ids = [
        r.episode_id
        for r in results
        if r.episode_id is not None and (request.keep_failed or r.outcome == "success")
    ]
    if not ids:
        return Collected(results, None)
    ds = st.create_dataset(
        store,
        name=request.dataset_name,
        episode_ids=ids,
        description=f"{len(ids)} scripted raw demos of {request.task}",
    )
    return Collected(results, ds.name, ids)


def scripted_demo_program(robot, ctx, request: ScriptedDemoRequest):
    """Rig program: one scripted raw demo (the unit of :func:`collect`)."""
    from backend.workflows.teach import scripted_teach_program

    return (yield from scripted_teach_program(robot, ctx, request.task, request.seed))


# ---------------------------------------------------------------- calibrate
def calibrate_program(robot, ctx, request: CalibrateRequest):
    """Rig program: the calibration run with the request's seed and axes; stores the fit
    (active with ``accept``) when the rig has a store. Returns (run, calibration id)."""
    from backend.workflows.calibration_run import (
        CalibrationRunConfig,
        calibration_program,
        store_calibration,
    )

    cfg = CalibrationRunConfig(seed=request.seed, matched_axes=tuple(request.axes))
    run = yield from calibration_program(robot, ctx, cfg)
    cal_id = None
    if ctx.store is not None:
        cal_id = store_calibration(ctx.store, run, accept=request.accept)
    return run, cal_id


def calibrate(store: st.Store, request: CalibrateRequest) -> tuple[Any, int | None]:
    """The calibration on a headless twin; (CalibrationRun, stored calibration id).
    Raises CalibrationRefused or EpisodeFailed, and stores nothing then."""
    from backend.workflows.headless import HeadlessRig

    rig = HeadlessRig(store=store)
    try:
        return rig.run(calibrate_program, request)
    finally:
        rig.close()


# ---------------------------------------------------------------- replay
def replay_args(store: st.Store, raw, labels: str, calibration: Any, cal_id: int | None) -> dict:
    """Keyword arguments of :func:`backend.workflows.replay.replay_program` for a headless
    label source (``copy`` takes the switch step of the newest earlier replay of the same
    raw demo that switched)."""
    from backend.workflows.replay import LabelSource, switch_step_for

    copied = copied_switch(store, raw.episode_id) if labels == "copy" else None
    switch = (
        switch_step_for(cast(LabelSource, labels), raw, copied)
        if labels in ("first_contact", "copy")
        else None
    )
    return {
        "calibration": calibration,
        "calibration_id": cal_id,
        "labels": labels,
        "switch_at": switch,
    }


def replay_dataset(rig, store: st.Store, raw_ids, *, fm: bool, labels: str):
    """Replay each raw demo; returns [(raw id, ReplayResult)]."""
    from backend.workflows.headless import EpisodeFailed
    from backend.workflows.replay import RawDemo, ReplayResult, replay_program

    calibration, cal_id = matching_calibration(store, fm)
    out = []
    for rid in raw_ids:
        raw = RawDemo.from_store(store, rid)
        kwargs = replay_args(store, raw, labels, calibration, cal_id)
        try:
            res = rig.run(replay_program, raw, **kwargs)
        except EpisodeFailed as exc:
            res = ReplayResult(exc.episode_id, "aborted", exc.reason, None, np.zeros((0, 4)))
        out.append((rid, res))
    return out


@dataclass
class Replayed:
    """What :func:`replay` did: [(raw id, ReplayResult)] and the dataset of the
    successful replays, and with ``keep_failed`` the complete failed ones too (None when
    there were none)."""

    results: list
    dataset: str | None
    keep_failed: bool = False

    @property
    def episodes(self) -> list[int]:
        """The successful replays."""
        return [r.episode_id for _, r in self.results if r.outcome == "success"]

    @property
    def kept(self) -> list[int]:
        """The replays the dataset holds."""
        keep = ("success", "failure") if self.keep_failed else ("success",)
        return [r.episode_id for _, r in self.results if r.outcome in keep]


def replay(store: st.Store, request: ReplayDatasetRequest) -> Replayed:
    """Replay every raw demo of ``request.dataset`` on a headless twin; the successful
    replays become dataset ``request.out_name``. ConfigError for an unknown or empty
    dataset, NoActiveCalibration when force matching has no calibration."""
    from backend.workflows.headless import HeadlessRig

    try:
        raw_ids = st.resolve_dataset(store, name=request.dataset)
    except st.NotFound as exc:
        raise ConfigError(str(exc)) from None
    if not raw_ids:
        raise ConfigError(f"dataset {request.dataset!r} has no usable episodes")
    rig = HeadlessRig(store=store)
    try:
        results = replay_dataset(
            rig, store, raw_ids, fm=request.force_matching, labels=request.labels
        )
    finally:
        rig.close()
    done = Replayed(results, None, request.keep_failed)
    if done.kept:
        failed = len(done.kept) - len(done.episodes)
        ds = st.create_dataset(
            store,
            name=request.out_name,
            episode_ids=done.kept,
            description=f"successful replays of {request.dataset}"
            if not failed
            else f"complete replays of {request.dataset}: {len(done.episodes)} succeeded, "
            f"{failed} failed kept (suboptimal data, as in the paper)",
        )
        done.dataset = ds.name
    return done


# ---------------------------------------------------------------- variants
def raw_ids_of(store: st.Store, dataset: str) -> list[int]:
    """The raw demos behind a dataset (its raw episodes, and the parents of its replays)."""
    ids = st.resolve_dataset(store, name=dataset)
    out: list[int] = []
    for i in ids:
        ep = st.get_episode(store, episode_id=i)
        rid = i if ep.kind == "raw" else ep.parent_id
        if rid is not None and rid not in out:
            out.append(rid)
    return out


@dataclass
class Variants:
    """What :func:`variants` did: the replays put in the new dataset (the successful ones,
    and with ``keep_failed`` the complete failed ones too), the new dataset (None when
    there were none or it was cancelled), the raw demos there were, how many were
    replayed and how many succeeded."""

    episodes: list[int]
    dataset: str | None
    replays: int
    replayed: int
    cancelled: bool = False
    succeeded: int = 0


def variants(
    store: st.Store,
    request: VariantsRequest,
    *,
    on_replay: Callable[[int, int, int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Variants:
    """Re-replay every raw demo behind ``request.dataset`` as ``request.variant`` on a
    headless twin; the successful replays (and with ``request.keep_failed`` the failed ones
    that ran to the end) become dataset ``request.out_name``.

    on_replay(done, total, succeeded) after each replay; should_stop() before each (True:
    stop, store no dataset, return with ``cancelled``). ConfigError for an unknown dataset
    or one without raw demos.
    """
    from backend.workflows.headless import HeadlessRig

    try:
        raw_ids = raw_ids_of(store, request.dataset)
    except st.NotFound as exc:
        raise ConfigError(str(exc)) from None
    if not raw_ids:
        raise ConfigError(f"dataset {request.dataset!r} has no usable raw demos")
    variant = request.variant
    fm = variant == "fm" or (
        variant in ("tactile_only", "visual_only")
        and request.force_matching
        and st.active_calibration(store) is not None  # optional here: no refusal
    )
    done: list[int] = []
    succeeded = 0
    rig = HeadlessRig(store=store)
    try:
        for k, rid in enumerate(raw_ids):
            if should_stop is not None and should_stop():
                return Variants(done, None, len(raw_ids), k, cancelled=True, succeeded=succeeded)
            if variant in ("no_fm", "fm"):
                try:
                    copied_switch(store, rid)
                    labels = "copy"
                except ConfigError:
                    labels = "first_contact"
            else:
                labels = "tactile" if variant == "tactile_only" else "visual"
            ((_, res),) = replay_dataset(rig, store, [rid], fm=fm, labels=labels)
            succeeded += res.outcome == "success"
            if res.outcome == "success" or (request.keep_failed and res.outcome == "failure"):
                done.append(res.episode_id)
            if on_replay is not None:
                on_replay(k + 1, len(raw_ids), succeeded)
    finally:
        rig.close()
    name = None
    if done:
        kept = len(done) - succeeded
        name = st.create_dataset(
            store,
            name=request.out_name,
            episode_ids=done,
            description=f"{variant} variant of {request.dataset}"
            + (f" ({succeeded} succeeded, {kept} failed kept)" if kept else ""),
        ).name
    return Variants(done, name, len(raw_ids), len(raw_ids), succeeded=succeeded)


# ---------------------------------------------------------------- force errors
def relative_error(raw: np.ndarray, replay: np.ndarray, mask: np.ndarray) -> float:
    """sum |replay - raw| / sum |raw| over the ``mask`` steps (T,) that both series
    reached and that are finite in both; NaN when there are none."""
    n = min(len(raw), len(replay))
    m = np.asarray(mask[:n], bool) & np.isfinite(raw[:n]) & np.isfinite(replay[:n])
    if not m.any():
        return float("nan")
    a, b = raw[:n][m], replay[:n][m]
    return float(np.sum(np.abs(b - a)) / max(np.sum(np.abs(a)), 1e-12))


def force_error(
    raw_wrench: np.ndarray, raw_contact: np.ndarray, replay_wrench: np.ndarray
) -> float:
    """Relative error of the replay's F~z against the raw demo's over the raw demo's
    in-contact steps: sum |F~z_rep - F~z_raw| / sum |F~z_raw| (steps the replay did not
    reach, because it ended early, are left out)."""
    return relative_error(raw_wrench[:, 2], replay_wrench[:, 2], raw_contact)
