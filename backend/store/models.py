"""Trained models: one row per checkpoint a training job produced.

The store only records where a checkpoint is and what made it (job,
dataset, observation set, profile, seed, calibration); the files belong to
the models package, under the data folder.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from backend.store import values as v
from backend.store.database import Store
from backend.store.errors import InvalidValue, ModelNotFound, NotFound
from backend.store.records import Model


def _from_row(r: dict[str, Any]) -> Model:
    return Model(
        id=r["id"],
        job_id=r["job_id"],
        dataset=r["dataset"],
        observation_set=r["observation_set"],
        profile=r["profile"],
        seed=r["seed"],
        calibration_id=r["calibration_id"],
        checkpoint_path=r["checkpoint_path"],
        metrics=v.from_json(r["metrics"]),
        created_at=r["created_at"],
    )


def register_model(
    store: Store,
    *,
    dataset: str,
    observation_set: str,
    profile: str,
    checkpoint_path: str,
    job_id: int | None = None,
    seed: int | None = None,
    calibration_id: int | None = None,
    metrics: Mapping[str, Any] | None = None,
) -> Model:
    """Record a trained checkpoint. The dataset, job and calibration must exist."""
    observation_set = v.text("observation_set", observation_set, max_len=200)
    profile = v.name("profile", profile)
    checkpoint_path = v.text("checkpoint_path", str(checkpoint_path), max_len=4096)
    if not checkpoint_path:
        raise InvalidValue("checkpoint_path", "must not be empty")
    seed = v.optional_int("seed", seed)
    metrics_json = v.json_object("metrics", metrics)
    with store.write() as db:
        if db.execute("SELECT 1 FROM datasets WHERE name = ?", (dataset,)).fetchone() is None:
            raise NotFound("dataset", dataset)
        for table, what, key in (
            ("jobs", "job", job_id),
            ("calibrations", "calibration", calibration_id),
        ):
            if (
                key is not None
                and db.execute(f"SELECT 1 FROM {table} WHERE id = ?", (key,)).fetchone() is None
            ):
                raise NotFound(what, key)
        cur = db.execute(
            "INSERT INTO models (job_id, dataset, observation_set, profile, seed, calibration_id,"
            " checkpoint_path, metrics, created_at) VALUES (?,?,?,?,?,?,?,?,?)",
            (
                job_id,
                dataset,
                observation_set,
                profile,
                seed,
                calibration_id,
                checkpoint_path,
                metrics_json,
                v.now_iso(),
            ),
        )
    return get_model(store, model_id=int(cur.lastrowid or 0))


def get_model(store: Store, *, model_id: int) -> Model:
    if isinstance(model_id, bool) or not isinstance(model_id, int):
        raise InvalidValue("model_id", f"{model_id!r} is not an integer id")
    rows = list(store.db.query("SELECT * FROM models WHERE id = ?", (model_id,)))
    if not rows:
        known = [int(r["id"]) for r in store.db.query("SELECT id FROM models ORDER BY id")]
        raise ModelNotFound(model_id, known)
    return _from_row(rows[0])


def list_models(
    store: Store, *, dataset: str | None = None, job_id: int | None = None
) -> list[Model]:
    """Models, newest first, optionally of one dataset and/or job."""
    clauses: list[str] = []
    params: list[Any] = []
    if dataset is not None:
        clauses.append("dataset = ?")
        params.append(dataset)
    if job_id is not None:
        clauses.append("job_id = ?")
        params.append(job_id)
    where = " AND ".join(clauses) or "1"
    return [
        _from_row(r)
        for r in store.db.query(f"SELECT * FROM models WHERE {where} ORDER BY id DESC", params)
    ]
