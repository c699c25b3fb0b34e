"""Calibrations: versioned fits (params, fit report, PNG plots); at most one active.

Versions count up from 1 in the order calibrations are created and never
change; activating one deactivates the previous in the same transaction
(a partial unique index makes two active rows impossible).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import sqlite_utils

from backend.store import values as v
from backend.store.database import Store
from backend.store.errors import InvalidValue, NoActiveCalibration, NotFound
from backend.store.images import is_png
from backend.store.records import Calibration

log = logging.getLogger(__name__)


def create_calibration(
    store: Store,
    *,
    params: Mapping[str, Any],
    fit_report: Mapping[str, Any] | None = None,
    plots: Mapping[str, bytes] | None = None,
    notes: str = "",
    activate: bool = False,
) -> Calibration:
    """Store a new calibration (next version). plots: name -> PNG bytes."""
    params_json = v.json_object("params", params)
    report_json = v.json_object("fit_report", fit_report)
    notes = v.text("notes", notes)
    plot_rows = []
    for name, png in (plots or {}).items():
        v.name("plot name", name)
        if not isinstance(png, bytes | bytearray) or not is_png(bytes(png)):
            raise InvalidValue(f"plots[{name!r}]", "must be PNG bytes")
        plot_rows.append((name, bytes(png)))
    with store.write() as db:
        version = db.execute("SELECT coalesce(max(version), 0) + 1 FROM calibrations").fetchone()[0]
        cur = db.execute(
            "INSERT INTO calibrations (version, created_at, params, fit_report, notes)"
            " VALUES (?,?,?,?,?)",
            (version, v.now_iso(), params_json, report_json, notes),
        )
        cal_id = int(cur.lastrowid or 0)
        for name, png in plot_rows:
            db.execute(
                "INSERT INTO calibration_plots (calibration_id, name, png) VALUES (?,?,?)",
                (cal_id, name, png),
            )
        if activate:
            _activate(db, cal_id)
    log.info("calibration %d (version %d) stored", cal_id, version)
    return get_calibration(store, calibration_id=cal_id)


def _row(db: sqlite_utils.Database, calibration_id: Any) -> dict[str, Any]:
    if isinstance(calibration_id, bool) or not isinstance(calibration_id, int):
        raise InvalidValue("calibration_id", f"{calibration_id!r} is not an integer id")
    rows = list(db.query("SELECT * FROM calibrations WHERE id = ?", (calibration_id,)))
    if not rows:
        raise NotFound("calibration", calibration_id)
    return rows[0]


def _from_row(db: sqlite_utils.Database, r: dict[str, Any], with_plots: bool) -> Calibration:
    plots = {
        name: bytes(png) if png is not None else b""
        for name, png in db.execute(
            f"SELECT name, {'png' if with_plots else 'NULL'} FROM calibration_plots"
            " WHERE calibration_id = ? ORDER BY name",
            (r["id"],),
        )
    }
    return Calibration(
        id=r["id"],
        version=r["version"],
        created_at=r["created_at"],
        params=v.from_json(r["params"]),
        fit_report=v.from_json(r["fit_report"]),
        active=bool(r["active"]),
        notes=r["notes"],
        plot_names=list(plots),
        plots=plots if with_plots else {},
    )


def get_calibration(store: Store, *, calibration_id: int, with_plots: bool = False) -> Calibration:
    db = store.db
    return _from_row(db, _row(db, calibration_id), with_plots)


def get_calibration_plot(store: Store, *, calibration_id: int, name: str) -> bytes:
    """One plot's PNG bytes."""
    db = store.db
    _row(db, calibration_id)
    row = db.execute(
        "SELECT png FROM calibration_plots WHERE calibration_id = ? AND name = ?",
        (calibration_id, name),
    ).fetchone()
    if row is None:
        names = [
            r[0]
            for r in db.execute(
                "SELECT name FROM calibration_plots WHERE calibration_id = ?", (calibration_id,)
            )
        ]
        raise NotFound(
            f"plot of calibration {calibration_id} (has: {', '.join(names) or 'none'})", name
        )
    return bytes(row[0])


def list_calibrations(store: Store) -> list[Calibration]:
    """Every calibration, newest version first (plots not loaded; see plot_names)."""
    db = store.db
    return [
        _from_row(db, r, False)
        for r in db.query("SELECT * FROM calibrations ORDER BY version DESC")
    ]


def _activate(db: sqlite_utils.Database, calibration_id: int) -> None:
    db.execute("UPDATE calibrations SET active = 0 WHERE active = 1 AND id != ?", (calibration_id,))
    db.execute("UPDATE calibrations SET active = 1 WHERE id = ?", (calibration_id,))


def activate_calibration(store: Store, *, calibration_id: int) -> Calibration:
    """Make this calibration the active one (the previous active one is deactivated)."""
    with store.write() as db:
        _row(db, calibration_id)
        _activate(db, calibration_id)
    log.info("calibration %d active", calibration_id)
    return get_calibration(store, calibration_id=calibration_id)


def active_calibration(store: Store) -> Calibration | None:
    """The active calibration, or None when none has been activated."""
    db = store.db
    rows = list(db.query("SELECT * FROM calibrations WHERE active = 1"))
    return _from_row(db, rows[0], False) if rows else None


def require_active_calibration(store: Store) -> Calibration:
    """The active calibration; :class:`NoActiveCalibration` (404) when none is active."""
    cal = active_calibration(store)
    if cal is None:
        raise NoActiveCalibration()
    return cal
