"""Review tab: find episodes (failed first), scrub their frames with synced plots, label.

Filters: kind, task, outcome, label, review flag, deleted ones too. Opening an episode
loads its steps (signals only); the timeline slider shows the wrist and STS frames of
that step (read from the store on demand) and draws the plots up to it over the whole
episode's time axis: F~ (Fx, Fy, Fz, tau_z; unscaled; 0 where not measured, i.e. in
visual mode), the measured tool position (m,
base frame), the commanded action's translation (m, tool frame; 0 for raw demos, which have no commanded action), and the flags: mode
label (1 = tactile), the STS contact flag and, on the twin, the true finger contact.
Labelling: outcome, failure reason, notes, review flag; soft delete with a reason,
restore, purge a deleted episode (its steps and frames, for good; pressed twice); export
to ``<data>/exports``; the store's disk use and a backup (:mod:`studio.ui.store_disk`). The complete episodes matching the filters can be
saved as a named dataset (for the Train tab) and exported (LeRobot v3.0, robomimic:
:mod:`studio.ui.dataset_export`).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from backend import store as st
from backend.store import values as store_values
from backend.store.images import decode as decode_frame
from sim.contract import IMAGE_SHAPE
from sim.tasks import TASKS
from studio.ui import forms
from studio.ui.dataset_export import DatasetExport
from studio.ui.review_deformation import DeformationReview
from studio.ui.session import CONFIRM_S
from studio.ui.store_disk import StoreDisk

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

ANY = "(any)"
NONE_FOUND = "(no episodes match)"
_BLANK = np.zeros(IMAGE_SHAPE, np.uint8)


def _decode(frame: st.Frame) -> np.ndarray:
    try:
        img = decode_frame(frame.data, frame.channels)
    except st.InvalidValue as exc:
        raise ValueError(f"frame {frame.index} ({frame.camera}) could not be decoded") from exc
    return np.repeat(img[..., None], 3, axis=2) if img.ndim == 2 else img


def _series(*labels: str, colors=("#e6194b", "#3cb44b", "#4363d8", "#f58231")) -> tuple:
    return ({"label": "t (s)"},) + tuple(
        {"label": lab, "stroke": colors[i % len(colors)], "width": 1.5}
        for i, lab in enumerate(labels)
    )


def heading(ep: st.Episode) -> str:
    """The opened episode's heading line: id, kind, task, seed, outcome (with the failure
    reason), steps and status; a deleted or aborted episode says why; the simulated STS
    optics its frames were drawn with, where it records them (a twin episode)."""
    why = f" ({ep.failure_reason})" if ep.failure_reason else ""
    status = {
        "deleted": f"deleted: {ep.deleted_reason}",
        "aborted": f"aborted: {ep.abort_reason}" if ep.abort_reason else "aborted",
    }.get(ep.status, ep.status)
    return (
        f"**Episode {ep.id}** {ep.kind} · {ep.task} · seed {ep.seed} · "
        f"**{ep.outcome}**{why} · {ep.step_count} steps · {status}"
        + (f" · purged {ep.purged_at[:10]}: steps and frames removed" if ep.purged_at else "")
        + (f" · replay of {ep.parent_id}" if ep.parent_id else "")
        + (f" · labels {', '.join(ep.labels)}" if ep.labels else "")
        + (f" · twin STS optics {optics}" if (optics := ep.settings.get("sts_optics")) else "")
    )


class EpisodeSignals:
    """An episode's per-step signals as arrays (T rows)."""

    def __init__(self, steps: list[st.Step]) -> None:
        n = len(steps)
        self.t = np.array([s.t for s in steps], float)
        self.wrench = np.array(
            [s.wrench if s.wrench is not None else [0.0] * 4 for s in steps], float
        ).reshape(n, 4)
        self.pos = np.array([s.measured_pose[:3] for s in steps], float).reshape(n, 3)
        self.action = np.array(
            [s.action[:3] if s.action is not None else [0.0] * 3 for s in steps], float
        ).reshape(n, 3)
        self.mode = np.array([1.0 if s.mode_label == "tactile" else 0.0 for s in steps])
        self.contact = np.array([1.0 if s.contact else 0.0 for s in steps])
        gt = [s.ground_truth or {} for s in steps]
        self.has_truth = any("contact" in g for g in gt)
        self.true_contact = np.array(
            [(1.5 if g.get("contact") else 0.5) if self.has_truth else 0.0 for g in gt]
        )
        self.labels = [s.mode_label or "-" for s in steps]


class ReviewPanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        with gui.add_folder("Find episodes"):
            self.kind = gui.add_dropdown("Kind", (ANY, *store_values.KINDS), initial_value=ANY)
            self.task = gui.add_dropdown("Task", (ANY, *TASKS), initial_value=ANY)
            self.outcome = gui.add_dropdown(
                "Outcome", (ANY, *store_values.OUTCOMES), initial_value=ANY
            )
            self.label_filter = gui.add_text("Label", "")
            self.flag = gui.add_dropdown(
                "Review flag", (ANY, "flagged", "not flagged"), initial_value=ANY
            )
            self.deleted = gui.add_checkbox("Include deleted", False)
            self.search = gui.add_button("Search (failed first)")
            self.error = forms.InlineError(gui)
            self.found = gui.add_markdown("")
            self.dataset_name = gui.add_text("Dataset name", "", hint="e.g. fm-replays-knob")
            self.save_dataset = gui.add_button("Save matches as a dataset")
            self.dataset_error = forms.InlineError(gui)
        self.exporter = DatasetExport(session)
        self.episode = gui.add_dropdown("Episode", (NONE_FOUND,), initial_value=NONE_FOUND)
        self.info = gui.add_markdown("")
        self.slider = gui.add_slider("Step", min=0, max=1, step=1, initial_value=0, disabled=True)
        self.readout = gui.add_markdown("")
        self.wrist = gui.add_image(_BLANK, label="wrist", format="jpeg")
        self.sts = gui.add_image(_BLANK, label="STS", format="jpeg")
        empty = (np.zeros(2),)
        self.plot_f = gui.add_uplot(
            empty * 5, _series("F~x", "F~y", "F~z", "tau_z"), title="F~", aspect=2.0
        )
        self.plot_p = gui.add_uplot(
            empty * 4, _series("x", "y", "z"), title="tool position (m)", aspect=2.0
        )
        self.plot_a = gui.add_uplot(
            empty * 4, _series("dx", "dy", "dz"), title="action translation (m)", aspect=2.0
        )
        self.plot_m = gui.add_uplot(
            empty * 4,
            _series("mode label (1 = tactile)", "STS contact", "true contact (twin, 0.5/1.5)"),
            title="mode and contact",
            aspect=2.0,
        )
        self.deformation = DeformationReview(gui, session)
        with gui.add_folder("Label"):
            self.set_outcome = gui.add_dropdown(
                "Outcome", store_values.OUTCOMES, initial_value="unknown"
            )
            self.failure_reason = gui.add_text("Failure reason", "")
            self.notes = gui.add_text("Notes", "")
            self.labels = gui.add_text(
                "Labels", "", hint="comma-separated; add or remove, then Save labels"
            )
            self.review = gui.add_checkbox("Flag for review", False)
            self.save = gui.add_button("Save labels")
            self.label_error = forms.InlineError(gui)
        with gui.add_folder("Mode switch (replays)"):
            self.switch_info = gui.add_markdown("open a replay to see its mode switch")
            self.correct = gui.add_button("Set the mode switch to this step", disabled=True)
            self.correct_error = forms.InlineError(gui)
        with gui.add_folder("Delete / restore / export", expand_by_default=False):
            self.delete_reason = gui.add_text("Delete reason", "")
            self.delete = gui.add_button("Delete (soft)", color="red")
            self.restore = gui.add_button("Restore")
            self.purge = gui.add_button("Purge (free disk)", color="red")
            self.export = gui.add_button("Export")
            self.manage_error = forms.InlineError(gui)
        self.disk = StoreDisk(gui, session)
        self.current: st.Episode | None = None
        self.signals: EpisodeSignals | None = None
        self.search.on_click(lambda _: self.run_search())
        self.save_dataset.on_click(lambda _: self._save_dataset())
        self.episode.on_update(lambda e: self.open_selected() if e.client else None)
        self.slider.on_update(lambda e: self.show_step(self._index()) if e.client else None)
        self.save.on_click(lambda _: self._save())
        self.correct.on_click(lambda _: self._correct())
        self.delete.on_click(lambda _: self._delete())
        self.restore.on_click(lambda _: self._restore())
        self.purge.on_click(lambda _: self._purge())
        self._purge_pending: tuple[int, float] | None = None
        self.export.on_click(lambda _: self._export())
        self.run_search()

    # ------------------------------------------------------------ finding
    def _filter(self) -> dict[str, Any]:
        f: dict[str, Any] = {}
        for key, handle in (("kind", self.kind), ("task", self.task), ("outcome", self.outcome)):
            if handle.value != ANY:
                f[key] = handle.value
        label = self.label_filter.value.strip()
        if label:
            f["label"] = label
        if self.flag.value != ANY:
            f["review"] = self.flag.value == "flagged"
        if self.deleted.value:
            f["include_deleted"] = True
        return f

    def run_search(self, open_first: bool = True) -> None:
        try:
            page = st.list_episodes(
                self.session.store, order="failed_first", limit=100, **self._filter()
            )
        except st.StoreError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        options = tuple(
            f"#{e.id} {e.kind} {e.task} · {e.outcome}"
            + {"deleted": " · DELETED", "aborted": " · ABORTED", "recording": " · RECORDING"}.get(
                e.status, ""
            )
            + (" · flagged" if e.review else "")
            for e in page.items
        ) or (NONE_FOUND,)
        self.episode.options = options
        self.found.content = (
            f"{page.total} episode(s) match; showing {len(page.items)}, failed first."
        )
        if not open_first and self.current is not None:
            mine = [o for o in options if o.startswith(f"#{self.current.id} ")]
            if mine:
                self.episode.value = mine[0]
            return
        if options[0] != NONE_FOUND:
            self.episode.value = options[0]
            self.open_selected()

    def _save_dataset(self) -> None:
        """The complete episodes matching the filters, frozen as a named dataset."""
        name = self.dataset_name.value.strip()
        if not name:
            self.dataset_error.show("Dataset name: give a name (letters, digits, - _ .)")
            return
        f = {k: val for k, val in self._filter().items() if k != "include_deleted"}
        try:
            ds = st.create_dataset(
                self.session.store,
                name=name,
                filter=st.EpisodeFilter(**f),
                description=f"saved from the Review tab: {f or 'all episodes'}",
            )
        except st.StoreError as exc:
            self.dataset_error.show(str(exc))
            return
        self.dataset_error.clear()
        self.session.notify("Dataset", f"{ds.name!r}: {len(ds.episode_ids)} episode(s)")
        self.session.app.broadcast_refresh("datasets")

    def on_store_changed(self, what: str) -> None:
        self.disk.on_store_changed(what)
        if what == "episodes":
            self.run_search(open_first=self.current is None)
        if what == "datasets":
            self.exporter.refresh(select=self.dataset_name.value.strip())

    # ------------------------------------------------------------ viewing
    def open_selected(self) -> None:
        try:
            episode_id = forms.option_id("Episode", self.episode.value, "search for episodes")
        except forms.FormError:
            return
        self.open(episode_id)

    def open(self, episode_id: int) -> None:
        store = self.session.store
        try:
            ep = st.get_episode(store, episode_id=episode_id)
            # a purged episode keeps only its row: heading and labels, no steps
            steps = [] if ep.purged_at else st.get_steps(store, episode_id=episode_id)
        except st.StoreError as exc:
            self.session.error(exc, "Open failed")
            return
        self.current = ep
        self.signals = EpisodeSignals(steps) if steps else None
        self.deformation.show(None if ep.purged_at else ep.id)
        self.info.content = heading(ep)
        self.set_outcome.value = ep.outcome
        self.failure_reason.value = ep.failure_reason or ""
        self.notes.value = ep.notes or ""
        self.labels.value = ", ".join(ep.labels)
        self.review.value = ep.review
        self._show_switch(ep)
        n = len(steps)
        self.slider.max = max(1, n - 1)
        self.slider.disabled = n < 2
        self.slider.value = 0
        self.show_step(0)

    def _index(self) -> int:
        n = 0 if self.signals is None else len(self.signals.t)
        return int(min(max(0, round(self.slider.value)), max(0, n - 1)))

    def show_step(self, i: int) -> None:
        ep, sig = self.current, self.signals
        if ep is None or sig is None:
            self.wrist.image = self.sts.image = _BLANK  # nothing of another episode's shows
            for plot in (self.plot_f, self.plot_p, self.plot_a, self.plot_m):
                plot.data = tuple(np.zeros(0) for _ in plot.data)
            self.readout.content = (
                f"purged on {ep.purged_at[:10]}: its steps and frames were removed"
                if ep is not None and ep.purged_at
                else "no steps"
            )
            return
        store = self.session.store
        with self.session.app.server.atomic():
            for cam, handle in (("wrist", self.wrist), ("sts", self.sts)):
                try:
                    handle.image = _decode(
                        st.get_frame(store, episode_id=ep.id, index=i, camera=cam)
                    )
                except (st.NotFound, st.EpisodePurged):  # purged since it was opened
                    handle.image = _BLANK
            k = i + 1
            x = sig.t
            xr = {"time": False, "auto": False, "range": (float(x[0]), float(x[-1]) + 1e-3)}
            for plot, cols in (
                (self.plot_f, sig.wrench.T),
                (self.plot_p, sig.pos.T),
                (self.plot_a, sig.action.T),
                (self.plot_m, (sig.mode, sig.contact, sig.true_contact)),
            ):
                if plot.scales != {"x": xr}:
                    plot.scales = {"x": xr}
                plot.data = (x[:k], *(np.asarray(c)[:k] for c in cols))
            w = sig.wrench[i]
            self.readout.content = (
                f"step {i} · t {x[i]:.1f} s · label **{sig.labels[i]}** · "
                f"F~ [{', '.join(f'{v:.2f}' for v in w)}] · contact "
                f"{'yes' if sig.contact[i] else 'no'}"
                + (
                    f" · true contact {'yes' if sig.true_contact[i] > 1 else 'no'}"
                    if sig.has_truth
                    else ""
                )
            )

    # ------------------------------------------------------------ labelling
    def _save(self) -> None:
        if self.current is None:
            self.label_error.show("open an episode first")
            return
        reason = self.failure_reason.value.strip()
        try:
            ep = st.annotate_episode(
                self.session.store,
                episode_id=self.current.id,
                outcome=self.set_outcome.value,
                failure_reason=(reason or None) if self.set_outcome.value == "failure" else None,
                notes=self.notes.value,
                labels=[x.strip() for x in self.labels.value.split(",") if x.strip()],
                review=bool(self.review.value),
            )
        except st.StoreError as exc:
            self.label_error.show(str(exc))
            return
        self.label_error.clear()
        self.session.notify("Saved", f"episode {ep.id}: {ep.outcome}")
        self.open(ep.id)
        self.run_search(open_first=False)  # the list's badges and the match count follow

    # ------------------------------------------------------------ mode switch corrections
    def _show_switch(self, ep: st.Episode) -> None:
        store = self.session.store
        self.correct.disabled = ep.kind != "replay"
        if ep.kind != "replay":
            self.switch_info.content = "only replays have a mode switch"
            return
        history = st.label_corrections(store, episode_id=ep.id)
        recorded = (
            history[0].recorded_step
            if history
            else st.effective_switch_step(store, episode_id=ep.id)
        )
        lines = [f"recorded switch: step **{recorded if recorded is not None else 'never'}**"]
        for c in history:
            lines.append(
                f"corrected to step **{c.switch_step}** by `{c.corrected_by}` at {c.corrected_at}"
            )
        if history:
            lines.append(f"in effect for re-replays: step **{history[-1].switch_step}**")
        lines.append("Scrub to the step where the finger touches, then set the switch there.")
        self.switch_info.content = "  \n".join(lines)

    def _correct(self) -> None:
        ep = self.current
        if ep is None or ep.kind != "replay":
            self.correct_error.show("open a replay first")
            return
        step = self._index()
        try:
            c = st.correct_switch_step(
                self.session.store,
                episode_id=ep.id,
                switch_step=step,
                corrected_by=self.session.client_id,
            )
        except st.StoreError as exc:
            self.correct_error.show(str(exc))
            return
        self.correct_error.clear()
        self.session.notify("Mode switch", f"replay {ep.id}: switch set to step {c.switch_step}")
        self._show_switch(ep)

    def _delete(self) -> None:
        if self.current is None:
            self.manage_error.show("open an episode first")
            return
        reason = self.delete_reason.value.strip()
        if not reason:
            self.manage_error.show("give a reason for deleting the episode")
            return
        self._change(lambda ep: st.delete_episode(self.session.store, episode_id=ep, reason=reason))

    def _restore(self) -> None:
        if self.current is None:
            self.manage_error.show("open an episode first")
            return
        self._change(lambda ep: st.restore_episode(self.session.store, episode_id=ep))

    def _purge(self) -> None:
        """Purge the open deleted episode, once the operator confirmed: the first press
        only asks, a second press for the same episode within :data:`CONFIRM_S` purges."""
        ep = self.current
        if ep is None:
            self.manage_error.show("open an episode first")
            return
        if ep.purged_at:
            self.manage_error.show(f"episode {ep.id} is already purged")
            return
        if ep.status != "deleted":
            self.manage_error.show(
                f"episode {ep.id} is {ep.status}: only a deleted episode can be purged "
                "(delete it first, with a reason)"
            )
            return
        now = time.monotonic()
        pending, self._purge_pending = self._purge_pending, None
        if pending is None or pending[0] != ep.id or now - pending[1] > CONFIRM_S:
            try:
                (c,) = st.purge_candidates(self.session.store, episode_ids=[ep.id])
            except st.StoreError as exc:
                self.manage_error.show(str(exc))
                return
            self._purge_pending = (ep.id, now)
            self.manage_error.clear()
            self.session.notify(  # a toast: seen wherever the panel is scrolled
                "Purge?",
                f"Press Purge again within {CONFIRM_S:.0f} s to remove episode {ep.id}'s "
                f"{c.steps} steps and {c.frames} frames ({c.frame_bytes / 1e6:.1f} MB) for "
                "good: it cannot be restored afterwards.",
            )
            return
        self._change(lambda i: st.purge_episodes(self.session.store, episode_ids=[i]))
        if self.current is not None and self.current.purged_at:
            self.session.notify("Purged", f"episode {ep.id}: steps and frames removed")
            self.session.app.broadcast_refresh("store")

    def _change(self, action) -> None:
        """Apply a store change to the open episode, reopen it and tell every browser."""
        assert self.current is not None
        try:
            action(self.current.id)
        except st.StoreError as exc:
            self.manage_error.show(str(exc))
            return
        self.manage_error.clear()
        self.open(self.current.id)
        self.session.app.broadcast_refresh("episodes")

    def _export(self) -> None:
        if self.current is None:
            self.manage_error.show("open an episode first")
            return
        try:
            path = st.export_episode(
                self.session.store,
                episode_id=self.current.id,
                data_dir=self.session.app.data_dir,
                overwrite=True,
            )
        except st.StoreError as exc:
            self.manage_error.show(str(exc))
            return
        self.manage_error.clear()
        self.session.notify("Exported", str(path))
        self.readout.content += f"  \nexported to `{path}`"

    def tick(self, snap: Snapshot) -> None:
        self.exporter.poll()
