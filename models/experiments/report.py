"""An experiment's results as the paper shows them: success per cell over seeds, the
paper's comparisons as differences, the mode-switch timing, and PNG figures.

- ``groups``: one row per (task, variant, observations, mode, demos) over its finished
  seeds: success mean, sample std and the half-width of a 95 % Student-t interval.
- ``effects``: ``fm`` = FM minus no-FM, ``sts`` = an observation set with the STS minus
  the same set without it, ``mode_switch`` = the switching policy minus the better of
  the fixed-mode ones; each matched on every other axis, per task and averaged over
  tasks (None when the spec has no such pair).
- ``switch_timing``: for every replay and rollout of the experiment that switched to
  tactile mode, the switch step minus the twin's true first contact (steps; negative:
  before contact), counted per task and per source (``replay fm``, ``policy nofm/all``).
  The paper could only annotate this by hand.
- ``figures``: ``success.png`` (grouped bars per task with 95 % interval whiskers),
  ``demos.png`` (success against demo count, when there is more than one) and
  ``switch_timing.png``, written under ``<data>/experiments/<name>/``.
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from backend import store as st
from models.experiments.spec import ExperimentSpec

TIMING_RANGE = 10  # steps either side of contact; further ones are counted at the ends


def ci95(values: list[float]) -> float | None:
    """Half-width of the 95 % Student-t interval of the mean (None for fewer than 2)."""
    if len(values) < 2:
        return None
    from scipy import stats

    sd = float(np.std(values, ddof=1))
    return float(stats.t.ppf(0.975, len(values) - 1) * sd / math.sqrt(len(values)))


def _keys(obs: str) -> frozenset[str]:
    from models.observations import OBSERVATION_SETS

    return frozenset(OBSERVATION_SETS[obs])


def cell_rows(spec: ExperimentSpec, jobs: dict[str, st.Job]) -> list[dict[str, Any]]:
    rows = []
    for cell in spec.cells():
        job = jobs.get(spec.cell_key(cell))
        res = (job.result or {}) if job is not None else {}
        rows.append(
            {
                **cell.to_dict(),
                "status": job.status if job is not None else "not run",
                "success_rate": res.get("success_rate")
                if job and job.status == "succeeded"
                else None,
                "episodes": res.get("episodes", 0),
                "model_id": res.get("model_id"),
                "job_id": job.id if job is not None else None,
                "error": job.message if job is not None and job.status == "failed" else None,
                "wall_s": res.get("wall_s"),
                "rollout_episodes": [r.get("episode_id") for r in res.get("rollouts", [])],
            }
        )
    return rows


def group_rows(cells: list[dict[str, Any]]) -> list[dict[str, Any]]:
    groups: dict[tuple, list[float]] = defaultdict(list)
    order: list[tuple] = []
    for c in cells:
        g = (c["task"], c["variant"], c["observations"], c["mode"], c["demos"])
        if g not in groups:
            order.append(g)
            groups[g] = []
        if c["success_rate"] is not None:
            groups[g].append(float(c["success_rate"]))
    out = []
    for g in order:
        rates = groups[g]
        out.append(
            {
                "task": g[0],
                "variant": g[1],
                "observations": g[2],
                "mode": g[3],
                "demos": g[4],
                "seeds": len(rates),
                "mean": float(np.mean(rates)) if rates else None,
                "std": float(np.std(rates, ddof=1)) if len(rates) > 1 else None,
                "ci95": ci95(rates),
            }
        )
    return out


def _effect(pairs: Iterable[tuple[str, float, float]]) -> dict[str, Any] | None:
    per: dict[str, list[float]] = defaultdict(list)
    for task, a, b in pairs:
        per[task].append(a - b)
    if not per:
        return None
    per_task = {t: float(np.mean(d)) for t, d in per.items()}
    return {
        "per_task": per_task,
        "mean": float(np.mean(list(per_task.values()))),
        "pairs": sum(len(d) for d in per.values()),
    }


def effects(groups: list[dict[str, Any]]) -> dict[str, Any]:
    from models.observations import STS_RGB

    by = {
        (g["task"], g["variant"], g["observations"], g["mode"], g["demos"]): g["mean"]
        for g in groups
        if g["mean"] is not None
    }
    fm, sts, switch = [], [], []
    for (task, variant, obs, mode, demos), mean in by.items():
        if variant == "fm" and (task, "nofm", obs, mode, demos) in by:
            fm.append((task, mean, by[(task, "nofm", obs, mode, demos)]))
        if STS_RGB in _keys(obs):
            without = _keys(obs) - {STS_RGB}
            for (t2, v2, o2, m2, d2), other in by.items():
                if (t2, v2, m2, d2) == (task, variant, mode, demos) and _keys(o2) == without:
                    sts.append((task, mean, other))
        if mode == "switch":
            fixed = [
                by[(task, variant, obs, m, demos)]
                for m in ("tactile", "visual")
                if (task, variant, obs, m, demos) in by
            ]
            if fixed:
                switch.append((task, mean, max(fixed)))
    return {"fm": _effect(fm), "sts": _effect(sts), "mode_switch": _effect(switch)}


# ---------------------------------------------------------------- switch timing
def _first(flags: list[bool]) -> int | None:
    return next((i for i, f in enumerate(flags) if f), None)


def episode_timing(store: st.Store, episode_id: int) -> int | None:
    """Switch step minus the true first contact of one episode (None: no switch or no
    contact). The switch step is the first step in tactile mode after a visual one (a
    replay's corrected label counts)."""
    ep = st.get_episode(store, episode_id=episode_id)
    steps = st.get_steps(store, episode_id=episode_id)
    contact = _first([bool((s.ground_truth or {}).get("handle_contact")) for s in steps])
    if contact is None:
        return None
    switch = st.effective_switch_step(store, episode_id=episode_id) if ep.kind == "replay" else None
    if switch is None:
        modes = [s.sts_mode for s in steps]
        if not modes or modes[0] != "visual":
            return None
        switch = _first([m == "tactile" for m in modes])
    return None if switch is None else int(switch) - contact


def switch_timing(
    store: st.Store, spec: ExperimentSpec, cells: list[dict[str, Any]]
) -> dict[str, Any]:
    from models.experiments.data import dataset_name

    counts: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(list))
    for task in spec.tasks:
        for variant in spec.variants:
            if "switch" not in spec.modes:
                continue
            name = dataset_name(spec, task, variant, "switch")
            try:
                ids = st.resolve_dataset(store, name=name)
            except st.NotFound:
                continue
            for i in ids:
                d = episode_timing(store, i)
                if d is not None:
                    counts[task][f"replay {variant}"].append(d)
    for c in cells:
        if c["mode"] != "switch":
            continue
        for i in c["rollout_episodes"]:
            if i is None:
                continue
            d = episode_timing(store, i)
            if d is not None:
                counts[c["task"]][f"policy {c['variant']}/{c['observations']}"].append(d)
    out: dict[str, Any] = {}
    for task, sources in counts.items():
        out[task] = {}
        for source, deltas in sources.items():
            clipped = np.clip(deltas, -TIMING_RANGE, TIMING_RANGE)
            hist = {
                str(k): int(np.sum(clipped == k)) for k in range(-TIMING_RANGE, TIMING_RANGE + 1)
            }
            out[task][source] = {
                "n": len(deltas),
                "median": float(np.median(deltas)),
                "within_2": float(np.mean(np.abs(np.asarray(deltas)) <= 2)),
                "histogram": {k: v for k, v in hist.items() if v},
            }
    return out


# ---------------------------------------------------------------- figures (OpenCV)
COLOURS = [
    (180, 119, 31),
    (14, 127, 255),
    (44, 160, 44),
    (40, 39, 214),
    (189, 103, 148),
    (75, 86, 140),
    (194, 119, 227),
    (127, 127, 127),
]  # BGR, a familiar palette
FONT = cv2.FONT_HERSHEY_SIMPLEX


def _text(img, text, org, scale=0.4, colour=(40, 40, 40), thick=1) -> None:
    cv2.putText(img, text, org, FONT, scale, colour, thick, cv2.LINE_AA)


def _canvas(w: int, h: int) -> np.ndarray:
    return np.full((h, w, 3), 255, np.uint8)


def _series_name(g: dict[str, Any], spec: ExperimentSpec) -> str:
    parts = []
    if len(spec.variants) > 1:
        parts.append(g["variant"])
    if len(spec.observations) > 1:
        parts.append(g["observations"])
    if len(spec.modes) > 1:
        parts.append(g["mode"])
    if len(spec.demos) > 1:
        parts.append(f"{g['demos']} demos")
    return " ".join(parts) or g["variant"]


def success_png(groups: list[dict[str, Any]], spec: ExperimentSpec, title: str) -> bytes:
    """Grouped bars: one group per task, one bar per series, whiskers the 95 % interval."""
    series = []
    for g in groups:
        name = _series_name(g, spec)
        if name not in series:
            series.append(name)
    tasks = list(spec.tasks)
    w = max(420, 90 + len(tasks) * (len(series) * 22 + 30))
    h = 300 + 16 * ((len(series) + 2) // 3)
    img = _canvas(w, h)
    x0, y0, y1 = 50, 40, 230
    _text(img, title, (10, 20), 0.5)
    for k in range(0, 11, 2):
        y = int(y1 - (y1 - y0) * k / 10)
        cv2.line(img, (x0, y), (w - 10, y), (230, 230, 230), 1)
        _text(img, f"{k * 10}", (x0 - 30, y + 4))
    cv2.line(img, (x0, y1), (w - 10, y1), (60, 60, 60), 1)
    _text(img, "success %", (4, y0 - 8), 0.35)
    width = (w - x0 - 20) / max(len(tasks), 1)
    bar = min(22, (width - 20) / max(len(series), 1))
    for ti, task in enumerate(tasks):
        left = x0 + ti * width + (width - bar * len(series)) / 2
        for si, name in enumerate(series):
            found: dict[str, Any] | None = next(
                (g for g in groups if g["task"] == task and _series_name(g, spec) == name), None
            )
            if found is None or found["mean"] is None:
                continue
            g = found
            xa, xb = int(left + si * bar), int(left + (si + 1) * bar) - 2
            ytop = int(y1 - (y1 - y0) * g["mean"])
            cv2.rectangle(img, (xa, ytop), (xb, y1), COLOURS[si % len(COLOURS)], -1)
            _text(img, f"{100 * g['mean']:.0f}", (xa, ytop - 4), 0.3)
            if g["ci95"] is not None:
                xm = (xa + xb) // 2
                lo = int(y1 - (y1 - y0) * max(0.0, g["mean"] - g["ci95"]))
                hi = int(y1 - (y1 - y0) * min(1.0, g["mean"] + g["ci95"]))
                cv2.line(img, (xm, lo), (xm, hi), (30, 30, 30), 1)
                cv2.line(img, (xm - 3, lo), (xm + 3, lo), (30, 30, 30), 1)
                cv2.line(img, (xm - 3, hi), (xm + 3, hi), (30, 30, 30), 1)
        _text(img, task, (int(x0 + ti * width + 4), y1 + 16), 0.38)
    for si, name in enumerate(series):
        x = 10 + (si % 3) * ((w - 20) // 3)
        y = y1 + 40 + 16 * (si // 3)
        cv2.rectangle(img, (x, y - 9), (x + 10, y + 1), COLOURS[si % len(COLOURS)], -1)
        _text(img, name, (x + 14, y), 0.38)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


def demos_png(groups: list[dict[str, Any]], spec: ExperimentSpec, title: str) -> bytes:
    """Success against demo count: one line per (task, series without demos)."""
    lines: dict[str, list[tuple[int, float]]] = defaultdict(list)
    for g in groups:
        if g["mean"] is None:
            continue
        name = (
            g["task"]
            + " "
            + " ".join(
                str(g[k])
                for k in ("variant", "observations", "mode")
                if len(
                    getattr(
                        spec,
                        {"variant": "variants", "observations": "observations", "mode": "modes"}[k],
                    )
                )
                > 1
            )
        )
        lines[name.strip()].append((g["demos"], g["mean"]))
    w, h = 460, 300 + 16 * len(lines)
    img = _canvas(w, h)
    x0, x1, y0, y1 = 50, w - 20, 40, 230
    _text(img, title, (10, 20), 0.5)
    dmin, dmax = min(spec.demos), max(spec.demos)
    span = max(dmax - dmin, 1)

    def px(d: float, s: float) -> tuple[int, int]:
        return int(x0 + (x1 - x0) * (d - dmin) / span), int(y1 - (y1 - y0) * s)

    for k in range(0, 11, 2):
        y = int(y1 - (y1 - y0) * k / 10)
        cv2.line(img, (x0, y), (x1, y), (230, 230, 230), 1)
        _text(img, f"{k * 10}", (x0 - 30, y + 4))
    for d in spec.demos:
        _text(img, str(d), (px(d, 0)[0] - 6, y1 + 16))
    _text(img, "demos", (x1 - 40, y1 + 32), 0.38)
    for i, (name, pts) in enumerate(lines.items()):
        pts.sort()
        c = COLOURS[i % len(COLOURS)]
        for a, b in itertools.pairwise(pts):
            cv2.line(img, px(*a), px(*b), c, 2, cv2.LINE_AA)
        for p in pts:
            cv2.circle(img, px(*p), 3, c, -1)
        _text(img, name, (14, y1 + 52 + 16 * i), 0.38, c)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


def timing_png(timing: dict[str, Any], title: str) -> bytes:
    """Histograms of switch step minus true contact, one row per (task, source)."""
    rows = [(t, s, v) for t, sources in timing.items() for s, v in sources.items()]
    n_bins = 2 * TIMING_RANGE + 1
    w, row_h = 520, 70
    img = _canvas(w, 40 + row_h * max(len(rows), 1) + 20)
    _text(img, title, (10, 20), 0.5)
    x0, x1 = 200, w - 10
    bw = (x1 - x0) / n_bins
    for r, (task, source, v) in enumerate(rows):
        top = 40 + r * row_h
        base = top + row_h - 18
        _text(img, task, (6, top + 20), 0.38)
        _text(img, f"{source} (n {v['n']})", (6, top + 36), 0.35)
        peak = max(v["histogram"].values(), default=1)
        for k, count in v["histogram"].items():
            i = int(k) + TIMING_RANGE
            xa = int(x0 + i * bw)
            ytop = int(base - (row_h - 28) * count / peak)
            cv2.rectangle(img, (xa + 1, ytop), (int(xa + bw) - 1, base), COLOURS[r % 8], -1)
        zero = int(x0 + (TIMING_RANGE + 0.5) * bw)
        cv2.line(img, (zero, top + 4), (zero, base), (0, 0, 200), 1)
        cv2.line(img, (x0, base), (x1, base), (60, 60, 60), 1)
        if r == len(rows) - 1:
            for k in (-TIMING_RANGE, -5, 0, 5, TIMING_RANGE):
                xk = int(x0 + (k + TIMING_RANGE + 0.5) * bw) - 4 * len(str(k))
                _text(img, str(k), (xk, base + 14), 0.33)
    ok, buf = cv2.imencode(".png", img)
    assert ok
    return buf.tobytes()


# ---------------------------------------------------------------- the report
def figures_dir(data_dir: Path, name: str) -> Path:
    return Path(data_dir) / "experiments" / name


def build_report(
    store: st.Store,
    spec: ExperimentSpec,
    jobs: dict[str, st.Job],
    *,
    data_dir: Path | None = None,
) -> dict[str, Any]:
    """The report of ``spec`` from its cell ``jobs`` (key -> latest job); writes the
    figures when ``data_dir`` is given."""
    cells = cell_rows(spec, jobs)
    groups = group_rows(cells)
    timing = switch_timing(store, spec, cells)
    report: dict[str, Any] = {
        "experiment": spec.name,
        "total": len(cells),
        "succeeded": sum(c["status"] == "succeeded" for c in cells),
        "failed": sum(c["status"] == "failed" for c in cells),
        "cells": cells,
        "groups": groups,
        "effects": effects(groups),
        "switch_timing": timing,
        "figures": {},
    }
    if data_dir is not None:
        out = figures_dir(data_dir, spec.name)
        out.mkdir(parents=True, exist_ok=True)
        figs = {"success": success_png(groups, spec, f"{spec.name}: success per task")}
        if len(spec.demos) > 1:
            figs["demos"] = demos_png(groups, spec, f"{spec.name}: success against demos")
        if timing:
            figs["switch_timing"] = timing_png(
                timing, f"{spec.name}: switch step - true first contact"
            )
        for name, png in figs.items():
            (out / f"{name}.png").write_bytes(png)
            report["figures"][name] = str(out / f"{name}.png")
    return report
