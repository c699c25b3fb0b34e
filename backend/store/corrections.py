"""Mode-switch label corrections: the step a replay *should* have switched at.

A committed episode never changes, so a correction made in Review is a row of its own
(table ``label_corrections``): the episode, the corrected switch step, the step the
recorded labels switched at, who corrected it (a client id) and when (UTC, ISO 8601).
The latest row of an episode is its effective switch step; earlier rows stay as the
history. Re-replays that copy an earlier replay's labels (``labels="copy"``, the
dataset variants) use the effective step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from backend.store import values as v
from backend.store.database import Store
from backend.store.errors import EpisodePurged, InvalidValue, NotFound


@dataclass(frozen=True)
class LabelCorrection:
    id: int
    episode_id: int
    switch_step: int
    recorded_step: int | None
    corrected_by: str
    corrected_at: str
    note: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _from_row(r: dict[str, Any]) -> LabelCorrection:
    return LabelCorrection(
        r["id"],
        r["episode_id"],
        r["switch_step"],
        r["recorded_step"],
        r["corrected_by"],
        r["corrected_at"],
        r["note"],
    )


def recorded_switch_step(store: Store, *, episode_id: int) -> int | None:
    """The first step whose stored mode label is tactile after visual ones, or None.

    A replay that was to switch (settings ``mode_policy`` "switch": the operator's or
    an automatic label) and is tactile from its first step switched at step 0: the
    operator pressed as the count-in ended. A tactile-only replay has no switch.
    """
    rows = store.db.execute(
        "SELECT idx, mode_label FROM steps WHERE episode_id = ? ORDER BY idx", (episode_id,)
    ).fetchall()
    if not rows:
        return None
    if rows[0][1] != "visual":
        if rows[0][1] != "tactile":
            return None
        row = store.db.execute(
            "SELECT json_extract(settings, '$.mode_policy') FROM episodes WHERE id = ?",
            (episode_id,),
        ).fetchone()
        return 0 if row is not None and row[0] == "switch" else None
    return next((int(i) for i, label in rows if label == "tactile"), None)


def correct_switch_step(
    store: Store, *, episode_id: int, switch_step: int, corrected_by: str, note: str = ""
) -> LabelCorrection:
    """Record that replay ``episode_id`` should switch at ``switch_step`` (0 .. steps-1)."""
    if isinstance(switch_step, bool) or not isinstance(switch_step, int):
        raise InvalidValue("switch_step", f"{switch_step!r} is not a whole number")
    by = v.text("corrected_by", corrected_by, max_len=64)
    if not by:
        raise InvalidValue("corrected_by", "say who corrects the label (a client id)")
    note = v.text("note", note, max_len=1000)
    recorded = recorded_switch_step(store, episode_id=episode_id)
    with store.write() as db:
        row = db.execute(
            "SELECT kind, step_count, purged_at FROM episodes WHERE id = ?", (episode_id,)
        ).fetchone()
        if row is None:
            raise NotFound("episode", episode_id)
        kind, count, purged_at = row
        if purged_at is not None:
            raise EpisodePurged(episode_id, purged_at)
        if kind != "replay":
            raise InvalidValue(
                "episode_id", f"episode {episode_id} is a {kind}; only replays have a mode switch"
            )
        if not 0 <= switch_step < int(count or 0):
            raise InvalidValue(
                "switch_step", f"{switch_step} is outside the replay's steps 0 to {int(count) - 1}"
            )
        cur = db.execute(
            "INSERT INTO label_corrections (episode_id, switch_step, recorded_step,"
            " corrected_by, corrected_at, note) VALUES (?,?,?,?,?,?)",
            (episode_id, switch_step, recorded, by, v.now_iso(), note),
        )
        new_id = int(cur.lastrowid or 0)
    rows = store.db.query("SELECT * FROM label_corrections WHERE id = ?", (new_id,))
    return _from_row(next(iter(rows)))


def label_corrections(store: Store, *, episode_id: int) -> list[LabelCorrection]:
    """Every correction of an episode, oldest first (the last is in effect)."""
    rows = store.db.query(
        "SELECT * FROM label_corrections WHERE episode_id = ? ORDER BY id", (episode_id,)
    )
    return [_from_row(r) for r in rows]


def effective_switch_step(store: Store, *, episode_id: int) -> int | None:
    """The latest correction's step, else the recorded labels' switch step."""
    history = label_corrections(store, episode_id=episode_id)
    if history:
        return history[-1].switch_step
    return recorded_switch_step(store, episode_id=episode_id)
