"""Datasets: named, frozen selections of complete episodes."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path

from backend import store as st
from backend.api.deps import StoreDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.catalog import DatasetIn, DatasetOut

router = APIRouter(prefix="/datasets", tags=["datasets"])


@router.post("", response_model=DatasetOut, status_code=201, responses=ERRORS)
def create_dataset(store: StoreDep, body: DatasetIn) -> Any:
    """From explicit ``episode_ids`` or a ``filter`` (the filter is kept with it)."""
    flt = None
    if body.filter is not None:
        flt = st.EpisodeFilter(**body.filter.model_dump(), status="complete")
    return st.create_dataset(
        store,
        name=body.name,
        description=body.description,
        episode_ids=body.episode_ids,
        filter=flt,
        calibration_id=body.calibration_id,
    ).to_dict()


@router.get("", response_model=list[DatasetOut])
def list_datasets(store: StoreDep) -> Any:
    return [d.to_dict() for d in st.list_datasets(store)]


@router.get("/{name}", response_model=DatasetOut, responses=ERRORS)
def get_dataset(store: StoreDep, name: Annotated[str, Path(max_length=64)]) -> Any:
    return st.get_dataset(store, name=name).to_dict()
