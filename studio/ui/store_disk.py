"""Review tab, "Store file (disk)": what the store and the data folder take on disk, and
a backup from the browser.

The line is what ``sts-studio store info`` prints, shortened: the file and its WAL, the
free pages new recordings reuse, the episodes, steps and frame bytes, what the deleted
episodes still hold (Purge frees it), the data folder's other entries, and the backups
in ``<data>/backups``. "Back up now" writes ``backups/studio-<UTC time>.db`` while the
studio runs (:func:`backend.store.backup_to_data_folder`: one consistent snapshot, so
a recording goes on meanwhile) in a worker thread, so the tab stays live while a large
store copies. Shrinking the file (VACUUM) stays on the command line and the API: it
holds the store's write lock for the whole copy, which a recording would wait on.
"""

from __future__ import annotations

import threading
from concurrent.futures import Future
from pathlib import Path
from typing import TYPE_CHECKING, Any

from backend import store as st
from backend.datadir import folder_usage
from studio.ui import forms

if TYPE_CHECKING:
    from studio.ui.protocols import UiSession

#: one backup at a time per process, whichever browser pressed it
_BACKING_UP = threading.Lock()


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def summary(usage: st.StoreUsage, folder: dict[str, int], backups: list[st.BackupFile]) -> str:
    """The panel's markdown: the store file, the rest of the data folder, the backups."""
    name = Path(usage.path).name
    episodes = sum(e["episodes"] for e in usage.episodes)
    steps = sum(e["steps"] for e in usage.episodes)
    frame_bytes = sum(e["frame_bytes"] for e in usage.episodes)
    lines = [
        f"**{name}**: {_mb(usage.file_bytes + usage.wal_bytes)} on disk, "
        f"{_mb(usage.reusable_bytes)} of it free pages that new recordings reuse  ",
        f"{_count(episodes, 'episode')}, {_count(steps, 'step')}, {_mb(frame_bytes)} of frames"
        + (f" ({usage.purged} purged)" if usage.purged else ""),
    ]
    if usage.purgeable:
        lines[-1] += "  "
        lines.append(
            f"deleted but not purged: {_count(usage.purgeable, 'episode')}, "
            f"{_mb(usage.purgeable_bytes)} (Purge in Delete / restore / export, or "
            "`sts-studio store purge`)"
        )
    others = {
        k: n
        for k, n in folder.items()
        if not k.startswith(name) and k != st.BACKUPS_FOLDER and n > 0
    }
    if others:
        lines[-1] += "  "
        lines.append("data folder: " + ", ".join(f"{k} {_mb(n)}" for k, n in others.items()))
    lines[-1] += "  "
    if backups:
        newest = backups[0]
        lines.append(
            f"{_count(len(backups), 'backup')} in `{st.BACKUPS_FOLDER}/`, {_mb(sum(b.file_bytes for b in backups))}; "
            f"newest `{newest.name}` ({_mb(newest.file_bytes)}, {newest.modified.replace('T', ' ')[:16]} UTC)"
        )
    else:
        lines.append(f"no backups yet in `{st.BACKUPS_FOLDER}/`")
    return "\n".join(lines)


class StoreDisk:
    """The folder in the Review tab (see the module docstring)."""

    def __init__(self, gui: Any, session: UiSession) -> None:
        self.session = session
        with gui.add_folder("Store file (disk)", expand_by_default=False):
            self.usage = gui.add_markdown("")
            self.refresh_button = gui.add_button("Refresh disk use")
            self.backup_button = gui.add_button("Back up now")
            self.error = forms.InlineError(gui)
        self.refresh_button.on_click(lambda _: self.refresh())
        self.backup_button.on_click(lambda _: self.start_backup())
        self.refresh()

    @property
    def data_dir(self) -> Path:
        return Path(self.session.app.data_dir)

    def refresh(self) -> None:
        try:
            usage = st.store_usage(self.session.store)
        except st.StoreError as exc:
            self.error.show(f"could not read the store's size: {exc}")
            return
        self.usage.content = summary(
            usage, folder_usage(self.data_dir), st.list_backups(self.data_dir)
        )

    def start_backup(self) -> None:
        if not _BACKING_UP.acquire(blocking=False):
            self.error.show("a backup is already running; it says when it is done")
            return
        self.error.clear()
        self.backup_button.disabled = True
        self.usage.content += "  \nbacking up…"
        try:
            future = self.session.app.executor.submit(
                st.backup_to_data_folder, self.session.store, self.data_dir
            )
        except RuntimeError as exc:  # the studio is shutting down
            _BACKING_UP.release()
            self.backup_button.disabled = False
            self.error.show(f"backup not started: {exc}")
            return
        future.add_done_callback(self._finished)

    def _finished(self, future: Future[st.BackupResult]) -> None:
        _BACKING_UP.release()
        self.backup_button.disabled = False
        try:
            result = future.result()
        except Exception as exc:  # a full disk, a store error: say it, keep the panel
            self.error.show(f"backup failed: {exc}")
            self.refresh()
            return
        path = Path(result.path)
        self.session.notify(
            "Backed up",
            f"{_count(result.episodes, 'episode')} to {st.BACKUPS_FOLDER}/{path.name} "
            f"({_mb(result.file_bytes)}, {result.seconds:.1f} s)",
        )
        self.session.app.broadcast_refresh("store")

    def on_store_changed(self, what: str) -> None:
        if what == "store":
            self.refresh()
