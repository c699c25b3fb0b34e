"""Helpers for the store tests: realistic small frames and short recorded episodes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from backend import store as st

POSE = [0.5, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0]
JOINTS = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]


def wrist_image(i: int) -> np.ndarray:
    """(120, 212, 3) uint8: a smooth gradient with a moving block (like a render)."""
    y, x = np.mgrid[0:120, 0:212]
    img = np.stack([(x + i) % 256, (y * 2) % 256, ((x + y) // 2) % 256], axis=-1).astype(np.uint8)
    img[40:80, 20 + i : 60 + i] = (200, 30, 30)
    return img


def sts_image(i: int) -> np.ndarray:
    """(120, 212, 3) uint8: a lit membrane with a 20 x 10 grid of bright dots."""
    img = np.full((120, 212, 3), (20, 60, 30), np.uint8)
    for r in range(10):
        for c in range(20):
            cy, cx = 6 + 12 * r, 6 + 10 * c + (i % 3)
            img[cy - 2 : cy + 3, cx - 2 : cx + 3] = (120, 255, 200)
    return img


def record(
    store: st.Store,
    *,
    steps: int = 3,
    kind: str = "raw",
    task: str = "FlatHandleOpen",
    outcome: str = "success",
    images: bool = True,
    **begin: object,
) -> st.Episode:
    """Record and finish a short episode; returns the committed row."""
    ep = st.begin_episode(
        store, kind=kind, task=task, start_joints=JOINTS, start_tool_pose=POSE, seed=0, **begin
    )
    for i in range(steps):
        st.append_step(
            store,
            episode_id=ep.id,
            t=0.1 * i,
            measured_pose=POSE,
            desired_pose=POSE,
            action=[0.01, 0, 0, 0, 0, 0, 1.0],
            joints=JOINTS,
            sts_mode="tactile" if i else "visual",
            mode_label="tactile",
            wrench=[0.0, 0.1 * i, 1.0, 0.0],
            contact=i > 0,
            ground_truth={"contact": i > 0, "door_angle": 0.01 * i},
            images={"wrist": wrist_image(i), "sts": sts_image(i)} if images else None,
        )
    reason = "slipped off the handle" if outcome == "failure" else None
    return st.finish_episode(store, episode_id=ep.id, outcome=outcome, failure_reason=reason)


def old_store_file(path, version: int):
    """A store file as a studio of schema ``version`` left it, holding one episode (id 1)
    still recording; returns ``(connection, sqlite_utils.Database)`` in autocommit."""
    import sqlite3

    import sqlite_utils

    from backend.store import schema

    path.parent.mkdir(parents=True, exist_ok=True)
    conn = sqlite3.connect(path, isolation_level=None)
    db = sqlite_utils.Database(conn)
    schema.migrate(db, path=path, upto=version)
    db.execute(
        "INSERT INTO episodes (kind, task, status, created_at) VALUES ('raw', 'GlassKnobOpen',"
        " 'recording', '2026-01-01T00:01:00Z')"
    )
    return conn, db


def insert_frame(db, idx: int, fmt: str, data: bytes, camera: str = "sts") -> None:
    """A frame of episode 1, straight into the frames table (120 x 212 x 3)."""
    db.execute(
        "INSERT INTO frames (episode_id, idx, camera, format, height, width, channels, data)"
        " VALUES (1, ?, ?, ?, 120, 212, 3, ?)",
        (idx, camera, fmt, data),
    )


def insert_step(db, idx: int = 0, sts_mode: str = "tactile") -> None:
    """A step of episode 1 with only the columns every schema has, straight into SQL."""
    pose = "[0.5,0,0.4,1,0,0,0]"
    db.execute(
        "INSERT INTO steps (episode_id, idx, t, measured_pose, desired_pose, sts_mode)"
        " VALUES (1, ?, ?, ?, ?, ?)",
        (idx, 0.1 * idx, pose, pose, sts_mode),
    )


def on_disk(path: Path) -> int:
    """Bytes of a store file and its WAL."""
    wal = path.with_name(path.name + "-wal")
    return path.stat().st_size + (wal.stat().st_size if wal.exists() else 0)


def three_in_a_dataset(store: st.Store) -> list[int]:
    """Three recorded 12-step episodes, in a dataset named ``three``; their ids."""
    ids = [record(store, steps=12).id for _ in range(3)]
    st.create_dataset(store, name="three", episode_ids=ids)
    return ids
