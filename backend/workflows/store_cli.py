"""``sts-studio store info|purge|backup``: what the store file holds, getting the disk of
deleted episodes back, and a consistent copy (:mod:`backend.store.maintenance`)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from backend.workflows.cli import DATA, JSON
from sim.configs import ConfigError


def _existing_store(data: Path | None) -> Any:
    from backend import store as st
    from backend.datadir import default_data_dir

    folder = Path(data) if data is not None else default_data_dir()
    if not (folder / st.DEFAULT_FILE_NAME).exists():
        raise ConfigError(f"no studio store in {folder}; pass --data with the studio's data folder")
    return st.Store.open_in(folder)


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


@dataclass(frozen=True)
class StoreInfoConfig:
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_info(cfg: StoreInfoConfig) -> int:
    from backend import store as st
    from backend.datadir import folder_usage

    with _existing_store(cfg.data) as store:
        usage = st.store_usage(store)
    folder = folder_usage(Path(usage.path).parent)
    print(f"store {usage.path}")
    print(
        f"  on disk {_mb(usage.file_bytes + usage.wal_bytes)} (file {_mb(usage.file_bytes)}, "
        f"WAL {_mb(usage.wal_bytes)}); {_mb(usage.reusable_bytes)} of it free pages, which "
        "new recordings reuse"
    )
    print(f"  {'kind':<12}{'status':<10}{'episodes':>9}{'steps':>9}{'frames':>9}{'frame MB':>10}")
    for e in usage.episodes:
        print(
            f"  {e['kind']:<12}{e['status']:<10}{e['episodes']:>9}{e['steps']:>9}"
            f"{e['frames']:>9}{e['frame_bytes'] / 1e6:>10.1f}"
            + (f"  ({e['purged']} purged)" if e["purged"] else "")
        )
    if usage.purgeable:
        print(
            f"  {usage.purgeable} deleted episodes still hold {_mb(usage.purgeable_bytes)} of "
            "frames: `sts-studio store purge` lists them, `--yes` removes them"
        )
    others = {name: size for name, size in folder.items() if not name.startswith("studio.db")}
    if others:
        print(
            "  beside it in the data folder: "
            + ", ".join(f"{name} {_mb(size)}" for name, size in others.items())
        )
    if cfg.json:
        print(json.dumps({**asdict(usage), "data_folder": folder}))
    return 0


@dataclass(frozen=True)
class StorePurgeConfig:
    episodes: list[int] = field(
        default_factory=list,
        metadata={"help": "purge these deleted episodes (default: every deleted episode)"},
    )
    older_than_days: float | None = field(
        default=None,
        metadata={"help": "only episodes deleted at least this many days ago"},
    )
    yes: bool = field(
        default=False,
        metadata={"help": "purge for good (without it the command only lists what it would)"},
    )
    vacuum: bool = field(
        default=False,
        metadata={
            "help": "then rewrite the file to give the freed disk back (needs no episode "
            "recording and free disk about the size of the store)"
        },
    )
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)

    def __post_init__(self) -> None:
        if self.older_than_days is not None and not self.older_than_days >= 0:
            raise ConfigError(f"--older-than-days must be 0 or more, got {self.older_than_days}")
        if any(i < 1 for i in self.episodes):
            raise ConfigError("--episodes: episode ids are whole numbers from 1")
        if self.vacuum and not self.yes:
            raise ConfigError("--vacuum rewrites the store: give --yes with it")


def run_purge(cfg: StorePurgeConfig) -> int:
    from backend import store as st

    with _existing_store(cfg.data) as store:
        try:
            todo = st.purge_candidates(
                store,
                episode_ids=cfg.episodes or None,
                older_than_days=cfg.older_than_days,
            )
        except st.StoreError as exc:
            raise ConfigError(str(exc)) from None
        size = sum(c.frame_bytes for c in todo)
        summary: dict[str, Any] = {
            "candidates": [asdict(c) for c in todo],
            "frame_bytes": size,
            "purged": [],
        }
        if not todo:
            msg = "no deleted episodes to purge"
            if cfg.older_than_days is not None:
                msg += (
                    f" that were deleted {cfg.older_than_days:g} or more days ago (those "
                    "deleted before schema 6 have no deletion time: name them with --episodes)"
                )
            print(msg)
        for c in todo:
            when = c.deleted_at[:19].replace("T", " ") if c.deleted_at else "before schema 6"
            print(
                f"  episode {c.id:>5} {c.kind:<11} {c.task:<18} {c.steps:>4} steps "
                f"{_mb(c.frame_bytes):>9}  deleted {when}: {c.deleted_reason}"
                + (f"  (in datasets {', '.join(c.datasets)})" if c.datasets else "")
                + (f"  ({c.children} episodes recorded from it)" if c.children else "")
            )
        if todo and not cfg.yes:
            print(
                f"nothing removed: add --yes to purge these {len(todo)} episodes "
                f"({_mb(size)} of frames) for good; they cannot be restored afterwards"
            )
        if todo and cfg.yes:
            try:
                done = st.purge_episodes(store, episode_ids=[c.id for c in todo])
            except st.StoreError as exc:
                raise ConfigError(str(exc)) from None
            summary.update(purged=done.purged, reusable_bytes=done.reusable_bytes)
            print(
                f"purged {len(done.purged)} episodes: {done.steps} steps, {done.frames} frames "
                f"({_mb(done.frame_bytes)}); the file now has {_mb(done.reusable_bytes)} of "
                "free pages, which new recordings reuse"
                + ("" if cfg.vacuum else " (--vacuum gives them back to the disk)")
            )
        if cfg.vacuum:
            try:
                result = st.vacuum(store)
            except st.StoreError as exc:
                raise ConfigError(str(exc)) from None
            summary["vacuum"] = asdict(result)
            print(
                f"vacuumed in {result.seconds:.1f} s: {_mb(result.file_bytes_before)} -> "
                f"{_mb(result.file_bytes_after)} on disk"
            )
    if cfg.json:
        print(json.dumps(summary))
    return 0


@dataclass(frozen=True)
class StoreBackupConfig:
    path: Path | None = field(
        default=None,
        metadata={
            "help": "the backup file to write (never overwritten); without one, "
            "<data>/backups/studio-<UTC time>.db, where the browser's backups go too",
            "positional": True,
        },
    )
    data: Path | None = field(default=None, metadata=DATA)
    json: bool = field(default=False, metadata=JSON)


def run_backup(cfg: StoreBackupConfig) -> int:
    from backend import store as st

    with _existing_store(cfg.data) as store:
        try:
            if cfg.path is None:
                result = st.backup_to_data_folder(store, Path(store.path).parent)
            else:
                result = st.backup(store, cfg.path)
        except st.StoreError as exc:
            raise ConfigError(str(exc)) from None
    print(
        f"backed up {result.episodes} episodes to {result.path} ({_mb(result.file_bytes)}, "
        f"{result.seconds:.1f} s); open it with --data on a folder holding it as studio.db"
    )
    if cfg.json:
        print(json.dumps(asdict(result)))
    return 0
