"""Calibrations: list, get, the active one, plots (PNG), activate."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path
from fastapi.responses import Response

from backend import store as st
from backend.api.deps import StoreDep
from backend.api.routes.rig import ERRORS
from backend.api.schemas.catalog import CalibrationOut

router = APIRouter(prefix="/calibrations", tags=["calibrations"])
CalibrationId = Annotated[int, Path(ge=1, le=2**62)]


def _out(cal: st.Calibration) -> dict[str, Any]:
    return {
        **cal.to_dict(),
        "plot_urls": [f"/calibrations/{cal.id}/plots/{name}" for name in cal.plot_names],
    }


@router.get("", response_model=list[CalibrationOut])
def list_calibrations(store: StoreDep) -> Any:
    """Every calibration, newest version first."""
    return [_out(c) for c in st.list_calibrations(store)]


@router.get("/active", response_model=CalibrationOut, responses=ERRORS)
def get_active(store: StoreDep) -> Any:
    return _out(st.require_active_calibration(store))  # NoActiveCalibration: 404


@router.get("/{calibration_id}", response_model=CalibrationOut, responses=ERRORS)
def get_calibration(store: StoreDep, calibration_id: CalibrationId) -> Any:
    return _out(st.get_calibration(store, calibration_id=calibration_id))


@router.get(
    "/{calibration_id}/plots/{name}",
    response_class=Response,
    responses={200: {"content": {"image/png": {}}}, **ERRORS},
)
def get_plot(
    store: StoreDep,
    calibration_id: CalibrationId,
    name: Annotated[str, Path(max_length=64)],
) -> Response:
    """One plot of the fit (scatter and fit per axis) as PNG."""
    png = st.get_calibration_plot(store, calibration_id=calibration_id, name=name)
    return Response(png, media_type="image/png")


@router.post("/{calibration_id}/activate", response_model=CalibrationOut, responses=ERRORS)
def activate(store: StoreDep, calibration_id: CalibrationId) -> Any:
    """Make this the calibration replays use (the previous one is deactivated)."""
    return _out(st.activate_calibration(store, calibration_id=calibration_id))
