"""Job launchers offered by ``sts-studio serve`` (``POST /jobs``, the UI's Train and
Evaluate tabs): job kind -> ``launch(store, config) -> Job``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from backend import store as st
from backend.jobs.runner import JOB_MODULES, launch


def _launcher(kind: str) -> Callable[[st.Store, Mapping[str, Any]], st.Job]:
    def launch_kind(store: st.Store, config: Mapping[str, Any]) -> st.Job:
        return launch(store, kind, config)

    launch_kind.__name__ = f"launch_{kind}"
    return launch_kind


#: an experiment's cells are started by the experiment (``sts-studio experiment run``), not
#: one by one over HTTP
NOT_OFFERED = ("experiment-cell",)
JOB_LAUNCHERS = {kind: _launcher(kind) for kind in JOB_MODULES if kind not in NOT_OFFERED}
