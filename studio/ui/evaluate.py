"""Evaluate tab: model, task, episodes, seed; launch; the results table.

One evaluation job through the studio's ``evaluate`` job launcher (the models package's
``python -m models.eval_job``; config ``model_id``, ``task``, ``episodes``,
``test_seed``). Each rollout is stored as an episode (open it in Review). The table
lists the job's ``result.rollouts`` (seed, verdict, reason, steps, episode) and the
success rate, as the job reports them; nothing is shown before the job reports.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from backend import store as st
from backend.workflows.requests import default_of
from models.request import MAX_EPISODES, EvalRequest
from sim.tasks import TASKS
from studio.ui import forms
from studio.ui.jobs_view import JobWatcher, launcher_for, not_available

if TYPE_CHECKING:
    from backend.rig.snapshot import Snapshot
    from studio.ui.protocols import UiSession

KIND = "evaluate"
NO_MODELS = "(no trained models yet)"


def model_options(store: st.Store) -> tuple[str, ...]:
    return tuple(_model_line(m) for m in st.list_models(store)) or (NO_MODELS,)


def _model_line(m: st.Model) -> str:
    """What tells two models apart: dataset, observations, profile, seed, steps, loss."""
    steps = m.metrics.get("steps")
    loss = m.metrics.get("final_loss")
    return (
        f"#{m.id} {m.dataset} · {m.observation_set} · {m.profile} · seed {m.seed} · "
        f"{steps if steps is not None else '?'} steps · final loss "
        + (f"{loss:.4g}" if isinstance(loss, int | float) else "?")
    )


def results_table(result: dict | None) -> str:
    rows = (result or {}).get("rollouts") or []
    if not rows or result is None:
        return ""
    lines = [
        f"**{result.get('task')}**: success rate **{100 * result.get('success_rate', 0):.0f}%** "
        f"over {len(rows)} episode(s)",
        "",
        "| # | seed | verdict | reason | steps | episode |",
        "|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(rows):
        verdict = "success" if r.get("success") else "failure"
        lines.append(
            f"| {i} | {r.get('seed')} | {verdict} | {r.get('reason') or ''} | "
            f"{r.get('steps')} | {r.get('episode_id') or '-'} |"
        )
    return "\n".join(lines)


class EvaluatePanel:
    def __init__(self, session: UiSession) -> None:
        self.session = session
        gui = session.gui
        models = model_options(session.store)
        self.model = gui.add_dropdown("Model", models, initial_value=models[0])
        self.refresh = gui.add_button("Refresh models")
        # the one set of defaults (CLI, jobs, here)
        task, episodes, seed = (
            default_of(EvalRequest, n) for n in ("task", "episodes", "test_seed")
        )
        self.task = gui.add_dropdown("Task", tuple(TASKS), initial_value=task)
        self.episodes = forms.integer_field(gui, "Episodes", episodes, 1, MAX_EPISODES)
        self.seed = forms.integer_field(gui, "First test seed", seed, 0, forms.MAX_SEED)
        self.error = forms.InlineError(gui)
        self.launch = gui.add_button("Launch evaluation", color="green")
        self.available = gui.add_markdown("")
        self.watch = JobWatcher(session, KIND, self._render)
        self.table = gui.add_markdown("")
        if launcher_for(session, KIND) is None:
            self.available.content = f"**Not available**: {not_available(session, KIND)}"
        with gui.add_folder("Live rollout (on the rig)"):
            gui.add_markdown(
                "One rollout of the model at the first test seed, run by the rig: watch the "
                "wrist view, the STS view and F~ in Live while the policy acts. **Stop** "
                "holds the arm (then Freedrive on in Teach to take over)."
            )
            self.live = gui.add_button("Roll out live", color="blue")
            self.stop = gui.add_button("Stop", color="red", visible=False)
            self.live_result = gui.add_markdown("")
        self._rollout: Any = None
        self.refresh.on_click(lambda _: self.on_store_changed("models"))
        self.launch.on_click(lambda _: self._launch())
        self.live.on_click(lambda _: self._roll_out())
        self.stop.on_click(lambda _: self._stop())

    def config(self) -> dict:
        episodes = forms.whole_number("Episodes", self.episodes.value, 1, MAX_EPISODES)
        test_seed = forms.whole_number("First test seed", self.seed.value, 0, forms.MAX_SEED)
        model_id = forms.option_id("Model", self.model.value, "train a model first (Train tab)")
        try:
            st.get_model(self.session.store, model_id=model_id)
        except st.StoreError as exc:
            raise forms.FormError(f"Model: {exc}") from None
        return {
            "model_id": model_id,
            "task": forms.task_name(self.task.value),
            "episodes": episodes,
            "test_seed": test_seed,
        }

    def _launch(self) -> None:
        s = self.session
        try:
            config = self.config()
            launcher = launcher_for(s, KIND)
            if launcher is None:
                raise forms.FormError(not_available(s, KIND))
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        self.error.clear()
        try:
            job = launcher(s.store, config)
        except Exception as exc:
            self.error.show(f"not launched: {exc}")
            return
        s.notify("Evaluation", f"launched job {job.id}")
        self.watch.refresh_list(select=job.id)
        self.watch.poll(force=True)

    def _roll_out(self) -> None:
        from models.policy import Policy
        from models.rollout_program import rollout_program

        s = self.session
        try:
            config = self.config()
            model = st.get_model(s.store, model_id=config["model_id"])
            # loaded here, not in the rig thread: the rig keeps its period meanwhile
            policy = Policy.from_checkpoint(Path(model.checkpoint_path))
        except forms.FormError as exc:
            self.error.show(str(exc))
            return
        except Exception as exc:
            self.error.show(f"Model: could not load its checkpoint: {exc}")
            return
        self.error.clear()
        if not s.require_control("roll a policy out"):
            return
        handle = s.run_program(
            rollout_program,
            policy,
            config["task"],
            config["test_seed"],
            policy_id=model.id,
            name="rollout",
        )
        if handle is not None:
            self._rollout = handle
            self.live_result.content = (
                f"Rolling model {model.id} out on {config['task']} (seed {config['test_seed']}) ..."
            )

    def _stop(self) -> None:
        h = self._rollout
        if h is not None and not h.done() and self.session.require_control("stop the rollout"):
            h.cancel(f"stopped by {self.session.client_id}")

    def _render(self, job: st.Job) -> None:
        self.table.content = results_table(job.result)

    def on_store_changed(self, what: str) -> None:
        if what == "models":
            options = model_options(self.session.store)
            current = self.model.value
            self.model.options = options
            if current in options:
                self.model.value = current

    def tick(self, snap: Snapshot) -> None:
        self.watch.poll()
        h = self._rollout
        running = h is not None and not h.done()
        if self.stop.visible != running:
            self.stop.visible = running
            self.live.disabled = running
        if h is not None and h.done():
            self._rollout = None
            if h.status == "succeeded" and h.result is not None:
                r = h.result
                why = f" ({r.reason})" if r.reason else ""
                self.live_result.content = (
                    f"Rollout **{r.episode_id}**: {r.outcome}{why}, {r.steps} steps"
                    + (" (aborted)" if r.aborted else "")
                )
            else:
                self.live_result.content = f"Rollout {h.status}: {h.error or h.cancel_reason}"
            self.session.app.broadcast_refresh("episodes")
