"""The store object: one SQLite file in WAL mode, one connection per thread.

Nothing is opened at import. ``Store.open(path)`` creates or migrates the
file and returns an object that hands each thread its own connection (the
rig thread records while HTTP handlers read). Other processes (jobs) open
the same file with their own ``Store``; SQLite's WAL locking serialises
writers and ``busy_timeout`` makes a writer wait instead of failing.
Every write goes through :meth:`Store.write` (``BEGIN IMMEDIATE``), so a
read-then-write never meets a stale snapshot.
"""

from __future__ import annotations

import contextlib
import logging
import sqlite3
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import sqlite_utils

from backend.store import recovery, schema
from backend.store.errors import InvalidValue, SchemaError, StoreBusy, StoreClosed, StoreFull
from backend.store.images import LOSSLESS

log = logging.getLogger(__name__)

DEFAULT_FILE_NAME = "studio.db"


def _is_full(exc: BaseException) -> bool:
    """SQLite's SQLITE_FULL: the disk or file system is full (or the file at its cap)."""
    if not isinstance(exc, sqlite3.OperationalError):
        return False
    code = getattr(exc, "sqlite_errorcode", None)  # Python 3.11+
    return code == sqlite3.SQLITE_FULL if code is not None else "is full" in str(exc)


#: the most of a store file SQLite maps into memory for reading (see ``Store._connect``)
MMAP_BYTES = 1 << 30
WristFormat = Literal["jpeg", "png", "zstd"]
StsFormat = Literal["zstd", "png"]
WRIST_FORMATS: tuple[str, ...] = ("jpeg", "png", "zstd")
STS_FORMATS: tuple[str, ...] = LOSSLESS  # the markers matter: never lossy


class Store:
    """An open episode store. Create with :meth:`open` or :meth:`open_in`.

    ``wrist_format``/``wrist_jpeg_quality`` choose how wrist frames are
    encoded; ``sts_format`` how STS frames are, always losslessly (the markers
    matter): ``zstd``, the studio's own layout (the default: the size of PNG,
    decoded about 5x faster; see :mod:`backend.store.images`), or ``png``.
    ``png_compression`` is the deflate level (0-9); a frame that deflate
    shrinks by less than ``png_min_saving`` (noisy sensor frames) is stored
    uncompressed, which decodes about 3x faster (see images.encode).
    """

    def __init__(
        self,
        path: Path,
        *,
        busy_timeout_s: float,
        wrist_format: WristFormat,
        wrist_jpeg_quality: int,
        png_compression: int,
        png_min_saving: float,
        sts_format: StsFormat = "zstd",
    ) -> None:
        self.path = path
        self.busy_timeout_s = busy_timeout_s
        self.wrist_format: WristFormat = wrist_format
        self.sts_format: StsFormat = sts_format
        self.wrist_jpeg_quality = wrist_jpeg_quality
        self.png_compression = png_compression
        self.png_min_saving = png_min_saving
        self._local = threading.local()
        self._lock = threading.Lock()
        self._connections: list[tuple[threading.Thread, sqlite_utils.Database]] = []
        self._closed = False
        # Episodes this object began and has not ended; close() aborts them.
        self.recording: set[int] = set()

    @classmethod
    def open(
        cls,
        path: Path | str,
        *,
        busy_timeout_s: float = 10.0,
        wrist_format: WristFormat = "jpeg",
        wrist_jpeg_quality: int = 90,
        png_compression: int = 1,
        png_min_saving: float = 0.2,
        sts_format: StsFormat = "zstd",
        recover: bool = True,
    ) -> Store:
        """Open (creating or migrating) the store file at ``path``.

        recover: mark episodes left ``recording`` by a process that no longer
        runs as ``aborted`` (see :func:`backend.store.recovery.recover_interrupted`).
        Raises SchemaTooNew for a file from a newer studio, SchemaError for a
        file that is not a usable SQLite database.
        """
        if wrist_format not in WRIST_FORMATS:
            raise InvalidValue.choice("wrist_format", wrist_format, WRIST_FORMATS)
        if sts_format not in STS_FORMATS:
            raise InvalidValue.choice("sts_format", sts_format, STS_FORMATS)
        if not 1 <= int(wrist_jpeg_quality) <= 100:
            raise InvalidValue("wrist_jpeg_quality", f"{wrist_jpeg_quality} is not in 1..100")
        if not 0 <= int(png_compression) <= 9:
            raise InvalidValue("png_compression", f"{png_compression} is not in 0..9")
        if not 0.0 <= float(png_min_saving) < 1.0:
            raise InvalidValue("png_min_saving", f"{png_min_saving} is not a fraction in [0, 1)")
        if busy_timeout_s <= 0:
            raise InvalidValue("busy_timeout_s", f"{busy_timeout_s} must be > 0 seconds")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        store = cls(
            path,
            busy_timeout_s=float(busy_timeout_s),
            wrist_format=wrist_format,
            wrist_jpeg_quality=int(wrist_jpeg_quality),
            png_compression=int(png_compression),
            png_min_saving=float(png_min_saving),
            sts_format=sts_format,
        )
        try:
            db = store.db
            mode = db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            if str(mode).lower() != "wal":
                raise SchemaError(f"store {path}: could not switch to WAL mode (got {mode!r})")
            schema.migrate(db, path=path)
        except sqlite3.DatabaseError as exc:
            store.close()
            raise SchemaError(f"store {path} is not a usable SQLite database: {exc}") from exc
        except BaseException:
            store.close()
            raise
        if recover:
            recovery.recover_interrupted(store)
        return store

    @classmethod
    def open_in(cls, data_dir: Path | str, **kwargs: object) -> Store:
        """Open ``<data_dir>/studio.db`` (the studio's default store file)."""
        return cls.open(Path(data_dir) / DEFAULT_FILE_NAME, **kwargs)  # type: ignore[arg-type]

    def _connect(self) -> sqlite_utils.Database:
        conn = sqlite3.connect(
            str(self.path),
            timeout=self.busy_timeout_s,
            isolation_level=None,  # we issue BEGIN/COMMIT ourselves
            check_same_thread=False,  # only so close() may run on another thread
        )
        conn.execute(f"PRAGMA busy_timeout = {int(self.busy_timeout_s * 1000)}")
        conn.execute("PRAGMA foreign_keys = ON")
        conn.execute("PRAGMA synchronous = NORMAL")
        # reads map the file instead of copying each page through read(): fetching a
        # 120-step episode's 240 frames (6.8 MB) took 3.8 ms instead of 5.2-6.6 (bench
        # store's episode, this 2-core machine); the map is address space, not memory
        conn.execute(f"PRAGMA mmap_size = {MMAP_BYTES}")
        return sqlite_utils.Database(conn, execute_plugins=False)

    @property
    def db(self) -> sqlite_utils.Database:
        """This thread's connection (created on first use)."""
        if self._closed:
            raise StoreClosed(f"store {self.path} is closed")
        db: sqlite_utils.Database | None = getattr(self._local, "db", None)
        if db is None:
            db = self._connect()
            with self._lock:
                self._prune_dead_threads()
                self._connections.append((threading.current_thread(), db))
            self._local.db = db
        return db

    def _prune_dead_threads(self) -> None:
        alive = []
        for thread, db in self._connections:
            if thread.is_alive():
                alive.append((thread, db))
            else:
                db.close()
        self._connections = alive

    @contextlib.contextmanager
    def write(self) -> Iterator[sqlite_utils.Database]:
        """A write transaction (``BEGIN IMMEDIATE`` ... ``COMMIT``); rolls back on error.

        Nested sqlite-utils calls inside it (``db.atomic()``, ``table.insert``)
        become savepoints of this transaction.
        """
        db = self.db
        try:
            db.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError as exc:
            if "locked" in str(exc) or "busy" in str(exc):
                raise StoreBusy(
                    f"store {self.path} stayed locked by another writer for over "
                    f"{self.busy_timeout_s:g} s; try again"
                ) from exc
            raise
        try:
            yield db
            db.execute("COMMIT")
        except BaseException as exc:
            db.rollback()
            if _is_full(exc):
                raise StoreFull(self.path) from exc
            raise

    def integrity_check(self) -> str:
        """``PRAGMA integrity_check``: ``"ok"`` or the problems SQLite found."""
        rows = self.db.execute("PRAGMA integrity_check").fetchall()
        return "\n".join(str(r[0]) for r in rows)

    @property
    def schema_version(self) -> int:
        return schema.user_version(self.db)

    def close(self) -> None:
        """Close every thread's connection. Using the store afterwards raises StoreClosed.

        Episodes begun through this object and still recording are aborted
        first (reason ``"store closed while recording"``).
        """
        if self._closed:
            return
        if self.recording:
            recovery.abort_unfinished(self)
        with self._lock:
            self._closed = True
            for _thread, db in self._connections:
                try:
                    db.close()
                except sqlite3.Error:  # pragma: no cover - closing is best effort
                    log.exception("closing a store connection")
            self._connections = []
        self._local = threading.local()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Store({str(self.path)!r})"
