"""Train one policy on a store dataset and register it: shared by the CLI and the job.

Files go under the data folder: ``models/<dataset>/<observation keys joined by +>/
<profile>-seed<seed>[-job<id>][-<n>]/checkpoint.pt``; a new run (or a resumed one) always gets
a folder of its own, so a registered model's checkpoint never changes. The store gets a models row (dataset,
observation set, profile, seed, calibration of the dataset, checkpoint path, metrics).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from backend import store as st
from backend.datadir import resolve_inside
from backend.store import models as store_models
from backend.store.records import Model
from models.errors import CheckpointError
from models.request import TrainRequest
from models.store_data import load_store_dataset
from models.trainer import Progress, Trainer, TrainResult

log = logging.getLogger(__name__)
CHECKPOINT_NAME = "checkpoint.pt"


@dataclass(frozen=True)
class TrainOutcome:
    result: TrainResult
    model: Model


def run_dir(data_dir: Path, request: TrainRequest, job_id: int | None = None) -> Path:
    """Where this run's files go (inside the data folder)."""
    leaf = f"{request.profile}-seed{request.seed}" + (f"-job{job_id}" if job_id is not None else "")
    return resolve_inside(
        Path(data_dir), "models", request.dataset, "+".join(request.observations), leaf
    )


def _numbered(base: Path) -> list[Path]:
    """``base``, ``base-2``, ``base-3``, ... as far as they exist (created in that order)."""
    out, n = [base], 2
    while (candidate := base.with_name(f"{base.name}-{n}")).exists():
        out.append(candidate)
        n += 1
    return out


def fresh_run_dir(base: Path) -> Path:
    """The first of ``base``, ``base-2``, ... without a checkpoint: a run never overwrites
    another run's files (a registered model's checkpoint never changes)."""
    for candidate in _numbered(base):
        if not (candidate / CHECKPOINT_NAME).exists():
            return candidate
    return base.with_name(f"{base.name}-{len(_numbered(base)) + 1}")


def latest_checkpoint(base: Path) -> Path | None:
    """The newest checkpoint among ``base``, ``base-2``, ... (None if there is none)."""
    found = [d / CHECKPOINT_NAME for d in _numbered(base) if (d / CHECKPOINT_NAME).exists()]
    return found[-1] if found else None


def train_from_store(
    store: st.Store,
    data_dir: Path,
    request: TrainRequest,
    job_id: int | None = None,
    progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TrainOutcome:
    """Load the dataset, train (resuming if asked and possible), register the model.

    Raises DatasetError, CheckpointError, RequestError or TrainingCancelled (after saving).
    """
    profile = request.training_profile()
    data, info = load_store_dataset(
        store,
        request.dataset,
        request.observations,
        (profile.image_width, profile.image_height),
        max_episodes=request.max_episodes,
        should_stop=should_stop,
    )
    base = run_dir(data_dir, request, job_id)
    source = None
    if request.resume_from_job is not None:
        source = latest_checkpoint(run_dir(data_dir, request, request.resume_from_job))
        if source is None:
            raise CheckpointError(
                f"job {request.resume_from_job} left no checkpoint for {request.dataset!r}, "
                f"{request.observation_set}, {request.profile}, seed {request.seed}"
            )
    elif request.resume:
        source = latest_checkpoint(base)
        if source is None:
            log.info("nothing to resume in %s; starting fresh", base)
    out = fresh_run_dir(base)
    trainer = Trainer(
        data,
        profile,
        seed=request.seed,
        checkpoint_path=out / CHECKPOINT_NAME,
        weights_path=Path(request.weights_path) if request.weights_path else None,
        metadata={
            "dataset": request.dataset,
            "profile": profile.name,
            "calibration_id": info.calibration_id,
            "job_id": job_id,
        },
        device=request.device,
        precision=request.precision,
    )
    if source is not None:
        trainer.resume(source)  # continues into a new folder: the source stays as it was
    log.info(
        "training %s on %r (%d samples, %s) with %s seed %d for %d steps -> %s",
        ",".join(request.observations),
        request.dataset,
        len(data),
        "mode output" if data.has_mode else f"fixed mode {data.fixed_mode:+.0f}",
        profile.name,
        request.seed,
        profile.steps,
        trainer.checkpoint_path,
    )
    result = trainer.run(progress=progress, should_stop=should_stop)
    model = store_models.register_model(
        store,
        dataset=request.dataset,
        observation_set=request.observation_set,
        profile=profile.name,
        checkpoint_path=str(result.checkpoint),
        job_id=job_id,
        seed=request.seed,
        calibration_id=info.calibration_id,
        metrics={
            "final_loss": result.final_loss,
            "steps": result.step,
            "samples": len(data),
            "episodes": len(data.episode_ids),
            "outputs": data.targets.shape[1],
            "weights_source": result.weights_source,
            "samples_per_s": result.samples_per_s,
            "loader_share": result.loader_share,
        },
    )
    log.info(
        "registered model %d (%s), final loss %.4g", model.id, result.checkpoint, result.final_loss
    )
    return TrainOutcome(result, model)
