"""Frame layouts: the studio's zstd frames come back exactly, bad bytes are refused with
a message, and a store from before schema 5 keeps its PNG frames and takes zstd ones."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest
from store_helpers import insert_frame, insert_step, old_store_file, record, sts_image

from backend import store as st
from backend.store import images, schema
from tests.fakes.sts_images import RealLikeSts


def _noisy_frames() -> list[np.ndarray]:
    sensor = RealLikeSts(seed=4)
    return [sensor.tactile() for _ in range(3)] + [sensor.visual()]


@pytest.mark.parametrize("shape", [(120, 212, 3), (120, 212), (1, 5, 3), (7, 1), (300, 2, 3)])
def test_zstd_frames_decode_to_the_exact_pixels(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(len(shape))
    image = rng.integers(0, 256, shape, dtype=np.uint8)
    enc = images.encode(image, "zstd")
    assert enc.format == "zstd" and enc.data[:4] == b"STSZ"
    out = images.decode(enc.data)
    assert out.dtype == np.uint8 and out.shape == image.shape
    np.testing.assert_array_equal(out, image)


def test_a_noisy_sensor_frame_is_no_larger_than_png_and_exact() -> None:
    for frame in _noisy_frames():
        z = images.encode(frame, "zstd")
        png = images.encode(frame, "png", png_min_saving=0.0)
        np.testing.assert_array_equal(images.decode(z.data), frame)
        assert len(z.data) < 1.1 * len(png.data) < frame.nbytes


def test_bad_zstd_bytes_are_refused_with_what_is_wrong() -> None:
    good = images.encode(sts_image(0), "zstd").data
    with pytest.raises(st.InvalidValue, match="too short"):
        images.decode(good[:6])
    with pytest.raises(st.InvalidValue, match="corrupt"):
        images.decode(good[:12] + b"\x00" * 40)
    newer = good[:4] + bytes([9]) + good[5:]
    with pytest.raises(st.InvalidValue, match=r"layout 9.*reads layout 1"):
        images.decode(newer)
    with pytest.raises(st.InvalidValue, match="not an STS zstd frame, a PNG or a JPEG"):
        images.decode(b"GIF89a" + b"\x00" * 20)


def test_a_schema_4_store_keeps_its_png_frames_and_records_zstd_ones(store_path: Path) -> None:
    other = store_path  # a file as a schema-4 studio left it, with a PNG episode
    conn, v4 = old_store_file(other, 4)
    insert_step(v4)
    insert_frame(v4, 0, "png", images.encode(sts_image(0), "png").data)
    with pytest.raises(sqlite3.IntegrityError):  # schema 4 knew PNG and JPEG only
        insert_frame(v4, 0, "zstd", b"\x00", camera="wrist")
    v4.execute("UPDATE episodes SET status = 'complete', step_count = 1 WHERE id = 1")
    conn.close()

    with st.Store.open(other) as store:
        assert store.schema_version == st.SCHEMA_VERSION
        assert store.integrity_check() == "ok"
        (step,) = st.get_steps(store, episode_id=1, images=True)
        np.testing.assert_array_equal(step.images["sts"], sts_image(0))
        assert st.get_frame(store, episode_id=1, index=0, camera="sts").format == "png"
        new = record(store, steps=2)
        assert st.get_frame(store, episode_id=new.id, index=1, camera="sts").format == "zstd"
        for s in st.get_steps(store, episode_id=new.id, images=True):
            np.testing.assert_array_equal(s.images["sts"], sts_image(s.index))
        with pytest.raises(sqlite3.IntegrityError):  # the check still holds other formats out
            store.db.execute(
                "INSERT INTO frames (episode_id, idx, camera, format, height, width, channels,"
                " data) VALUES (1, 0, 'wrist', 'gif', 1, 1, 1, x'00')"
            )


def test_where_sqlite_will_not_write_its_schema_the_frames_table_is_rebuilt(
    store_path: Path,
) -> None:
    """The fallback of the schema-5 migration (a defensive-mode SQLite refuses to write
    its schema): the frames table is rebuilt with its rows, its unique key and its
    guards."""
    conn, db = old_store_file(store_path, 4)
    insert_frame(db, 0, "png", images.encode(sts_image(1), "png").data)
    db.execute("BEGIN IMMEDIATE")
    schema._v5(db, in_place=False)
    db.execute("PRAGMA user_version = 5")
    db.execute("COMMIT")
    insert_frame(db, 1, "zstd", images.encode(sts_image(2), "zstd").data)
    with pytest.raises(sqlite3.IntegrityError):  # the unique key came along
        insert_frame(db, 1, "zstd", b"\x00")
    with pytest.raises(sqlite3.DatabaseError, match="recorded frames never change"):
        db.execute("UPDATE frames SET idx = 7 WHERE idx = 0")
    db.execute("UPDATE episodes SET status = 'complete', step_count = 0 WHERE id = 1")
    with pytest.raises(sqlite3.DatabaseError, match="only be added to an episode that is"):
        insert_frame(db, 2, "zstd", b"\x00")
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    conn.close()
    with st.Store.open(store_path) as store:
        got = {
            i: images.decode(st.get_frame(store, episode_id=1, index=i, camera="sts").data)
            for i in (0, 1)
        }
        np.testing.assert_array_equal(got[0], sts_image(1))
        np.testing.assert_array_equal(got[1], sts_image(2))
