"""Train tab: dataset, observation set, profile, seeds (and optional steps); launch.

One training job per seed, through the studio's ``train`` job launcher (the models
package's ``python -m models.train_job``), config keys as in
:class:`models.request.TrainRequest`. The form is checked first: the dataset must exist
and hold episodes, the observation set and profile must be known, seeds and steps
whole numbers >= 0 (steps 0 = the profile's own). Followed below: progress, message,
loss curve (``result.loss_curve``), log tail, cancel.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from backend import store as st
from backend.workflows.requests import default_of
from models.observations import OBSERVATION_SETS
from models.profiles import PROFILES
from models.request import MAX_STEPS, TrainRequest
from studio.ui import forms
from studio.ui.jobs_view import JobWatcher, launcher_for, not_available

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

KIND = "train"
NO_DATASETS = "(no datasets yet)"


def _choices() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Observation sets and training profiles the models package offers (no torch import)."""
    return tuple(OBSERVATION_SETS), tuple(PROFILES)


def dataset_options(store: st.Store) -> tuple[str, ...]:
    return tuple(d.name for d in st.list_datasets(store)) or (NO_DATASETS,)


class TrainPanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        obs_sets, profiles = _choices()
        datasets = dataset_options(session.store)
        self.dataset = gui.add_dropdown("Dataset", datasets, initial_value=datasets[0])
        self.refresh = gui.add_button("Refresh datasets")
        # the one set of defaults (CLI, jobs, here)
        (observations,) = default_of(TrainRequest, "observations")
        self.observations = gui.add_dropdown("Observations", obs_sets, initial_value=observations)
        profile = default_of(TrainRequest, "profile")
        self.profile = gui.add_dropdown("Profile", profiles, initial_value=profile)
        seed = default_of(TrainRequest, "seed")
        self.seeds = gui.add_text("Seeds", str(seed), hint="one or more, e.g. 0 or 0,1,2")
        self.steps = forms.integer_field(gui, "Steps (0 = profile)", 0, 0, MAX_STEPS)
        self.error = forms.InlineError(gui)
        self.launch = gui.add_button("Launch training", color="green")
        self.available = gui.add_markdown("")
        self.watch = JobWatcher(session, KIND, self._render)
        self.curve = gui.add_uplot(
            (np.zeros(2), np.zeros(2)),
            ({"label": "step"}, {"label": "loss", "stroke": "#4363d8", "width": 1.5}),
            title="loss",
            scales={"x": {"time": False}},
            aspect=2.0,
        )
        if launcher_for(session, KIND) is None:
            self.available.content = f"**Not available**: {not_available(session, KIND)}"
        self.refresh.on_click(lambda _: self.on_store_changed("datasets"))
        self.launch.on_click(lambda _: self._launch())

    def configs(self) -> list[dict]:
        """One job config per seed, or FormError."""
        store = self.session.store
        seeds = forms.number_list("Seeds", self.seeds.value, 0)
        steps = forms.whole_number("Steps", self.steps.value, 0, MAX_STEPS)
        name = str(self.dataset.value)
        if name == NO_DATASETS or not name:
            raise forms.FormError(
                "Dataset: the store has no datasets yet; make one in the Review tab: search "
                "episodes, then 'Save matches as a dataset'"
            )
        try:
            ids = st.resolve_dataset(store, name=name)
        except st.StoreError as exc:
            raise forms.FormError(f"Dataset: {exc}") from None
        if not ids:
            raise forms.FormError(f"Dataset: {name!r} is empty (no episodes left in it)")
        obs_sets, profiles = _choices()
        observations = forms.choice("Observations", self.observations.value, obs_sets)
        profile = forms.choice("Profile", self.profile.value, profiles)
        base: dict[str, object] = {
            "dataset": name,
            "observations": observations,
            "profile": profile,
        }
        if steps:
            base["steps"] = steps
        return [{**base, "seed": seed} for seed in seeds]

    def _launch(self) -> None:
        s = self.session
        launcher = launcher_for(s, KIND)
        try:
            configs = self.configs()
            if launcher is None:
                raise forms.FormError(not_available(s, KIND))
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        last = None
        for config in configs:
            try:
                last = launcher(s.store, config)
            except Exception as exc:  # the launcher's own validation (RequestError, ...)
                self.error.show(f"not launched: {exc}")
                break
        if last is not None:
            s.notify("Training", f"launched job {last.id} ({len(configs)} seed(s))")
            self.watch.refresh_list(select=last.id)
            self.watch.poll(force=True)

    def _render(self, job: st.Job) -> None:
        curve = (job.result or {}).get("loss_curve") or []
        if len(curve) >= 2:
            a = np.asarray(curve, float)
            self.curve.data = (a[:, 0], a[:, 1])

    def on_store_changed(self, what: str) -> None:
        if what == "datasets":
            current = self.dataset.value
            options = dataset_options(self.session.store)
            self.dataset.options = options
            if current in options:
                self.dataset.value = current

    def tick(self, snap: Snapshot) -> None:
        self.watch.poll()
