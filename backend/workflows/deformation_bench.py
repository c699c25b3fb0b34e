"""``sts-studio bench deformation``: the twin's STS footage against the real sensor's.

Per task, scripted raw demos are taught through the rig into a scratch store (as
``collect`` does), and each demo's recorded STS stream is run through the pipeline as
the rig ran it (:func:`backend.sts.stream.reprocess`, with the tracker restarts the
episode recorded). Over each demo's contact frames (the processor's contact flag):

- ``markers``, ``pitch_px``: reference markers and their median pitch;
- ``p95_pitch``: the typical frame's 95th-percentile marker displacement in pitches
  (the median over contact frames), ``max_pitch``: the largest displacement seen;
- ``unmatched``: the median share of reference markers the tracker did not match;
- ``shear_corr``: the correlation over contact steps of F~x and F~y with the true
  shear force on the membrane (tool x and y, the twin's ground truth recorded with each
  step), i.e. how well the tracked markers follow what the finger feels;
- ``flag_lag``: steps from the twin's true first touch (ground truth) to the first
  frame the contact flag is on (None when either never comes), and ``flag_early``: the
  frames flagged before that touch, i.e. how soon the STS alone says contact (what a
  ``first_contact`` replay label follows);
- ``true_p95_pitch``, ``true_max_pitch``: the same two displacement figures from the
  simulator's own dot positions in those frames, so a tracker that misreads (dots
  jumping past its window take their neighbours' identities) shows as a gap between
  the tracked and the true figures, and what the optics and mechanics do shows alone.

A task row gives the range over demos. :data:`backend.sts.statistics.REAL_STS` is what
the same processor measures on real STS footage at 212 x 120 (DESIGN.md section 4), and
:func:`targets` says which of the twin's figures are in the band of the real ones.
The twin's optics preset is ``--sts-optics`` (or ``$STS_STUDIO_STS_OPTICS``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from backend.sts.statistics import REAL_STS as REAL
from backend.sts.statistics import summarise
from sim.configs import ConfigError

log = logging.getLogger(__name__)

#: The bands the twin should be in (issue 15): p95 within 0.2-0.7 pitch, the largest
#: within 1 pitch, marker count and pitch within 20 % of the real sensor's.
P95_BAND = (0.2, 0.7)
MAX_PITCH = 1.0
COUNT_TOLERANCE = 0.2


@dataclass(frozen=True)
class BenchDeformationConfig:
    """Options of ``sts-studio bench deformation``."""

    tasks: list[str] = field(
        default_factory=list, metadata={"help": "tasks to teach (default: all four)"}
    )
    demos: int = field(default=5, metadata={"help": "scripted demos per task (1..20)"})
    seed: int = field(default=0, metadata={"help": "first demo seed"})
    data: Path | None = field(
        default=None, metadata={"help": "scratch data folder (default: a temporary one)"}
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        from sim.tasks import TASKS

        if not 1 <= self.demos <= 20:
            raise ConfigError(f"--demos {self.demos}: must be in 1..20")
        if self.seed < 0:
            raise ConfigError(f"--seed {self.seed}: must be >= 0")
        for task in self.tasks:
            if task not in TASKS:
                raise ConfigError(f"--tasks {task!r}: unknown task; valid: {', '.join(TASKS)}")


def _corr(a: np.ndarray, b: np.ndarray) -> float | None:
    if len(a) < 3 or np.std(a) < 1e-12 or np.std(b) < 1e-12:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def episode_deformation(
    steps: list, true_motion: list[tuple[float, float]] | None = None
) -> dict[str, Any] | None:
    """One recorded episode's figures (see the module docstring); None without a tactile
    frame. ``steps``: its :class:`backend.store.Step` list with STS images loaded.
    ``true_motion``: per tactile frame rendered for the episode, the simulator's own
    95th-percentile and largest dot displacement in px (its last entries are the
    recorded tactile frames); gives ``true_p95_pitch`` and ``true_max_pitch`` over the
    same contact frames, so that what the tracker misreads shows beside what moved."""
    from backend.sts.stream import reprocess

    frames = [s for s in steps if "sts" in s.images]
    readings = list(reprocess((s.sts_mode, s.images["sts"], s.sts_reference) for s in frames))
    rows = [(s, r) for s, r in zip(frames, readings, strict=True) if r is not None]
    if not rows:
        return None
    moved = list(true_motion or [])
    moved = moved[-len(rows) :] if len(moved) >= len(rows) else []
    contact = []  # (step, reading, its deformation statistics) of the contact frames
    true_contact = []  # the simulator's (p95, max) px in those frames
    for k, (s, r) in enumerate(rows):
        stats = r.deformation if r.contact else None
        if stats is not None:
            contact.append((s, r, stats))
            if moved:
                true_contact.append(moved[k])
    markers = max((len(r.reference) for _, r in rows if r.has_reference), default=0)
    out: dict[str, Any] = {"tactile_frames": len(rows), "contact_frames": len(contact)}
    touched = next((s.index for s, _ in rows if (s.ground_truth or {}).get("contact")), None)
    flagged = next((s.index for s, r in rows if r.contact), None)
    out["flag_lag"] = None if touched is None or flagged is None else flagged - touched
    out["flag_early"] = (
        0 if touched is None else sum(1 for s, r in rows if r.contact and s.index < touched)
    )
    out["markers"] = markers
    if not contact:
        return {**out, "pitch_px": None, "p95_pitch": None, "max_pitch": None}
    summary = summarise({"contact": True, "deformation": d.to_dict()} for _, _, d in contact)
    out["pitch_px"] = summary["pitch_px"]
    out["p95_pitch"] = summary["disp_p95_pitch"]["median"]
    out["max_pitch"] = summary["disp_max_pitch"]["max"]
    out["unmatched"] = summary["unmatched"]["median"]
    if true_contact and out["pitch_px"] > 0:
        tm = np.array(true_contact, float) / out["pitch_px"]
        out["true_p95_pitch"] = float(np.median(tm[:, 0]))
        out["true_max_pitch"] = float(tm[:, 1].max())
    truth = [s.ground_truth or {} for s, _, _ in contact]
    true_f = np.array([t.get("wrench", [0.0] * 6)[:2] for t in truth], float).reshape(-1, 2)
    est = np.array([r.wrench[:2] for _, r, _ in contact], float).reshape(-1, 2)
    out["shear_corr"] = [_corr(est[:, i], true_f[:, i]) for i in range(2)]
    return out


def _span(values: list[float | None]) -> list[float] | None:
    vals = [v for v in values if v is not None]
    return [float(min(vals)), float(max(vals))] if vals else None


def _median(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.median(vals)) if vals else None


def _mean(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def targets(row: dict[str, Any]) -> dict[str, bool | None]:
    """Which of a task row's figures are in the real sensor's band (None: no data)."""

    def within(span, lo: float, hi: float) -> bool | None:
        return None if span is None else bool(lo <= span[0] and span[1] <= hi)

    count, pitch = float(np.mean(REAL["markers"])), float(np.mean(REAL["pitch_px"]))
    tol = COUNT_TOLERANCE
    return {
        "p95_pitch": within(row["p95_pitch"], *P95_BAND),
        "max_pitch": within(row["max_pitch"], 0.0, MAX_PITCH),
        "markers": within(row["markers"], count * (1 - tol), count * (1 + tol)),
        "pitch_px": within(row["pitch_px"], pitch * (1 - tol), pitch * (1 + tol)),
    }


def watch_dots(sensor: Any, into: list[tuple[float, float]]) -> None:
    """Append to ``into``, for every tactile frame ``sensor`` (the twin's
    :class:`sim.sts.simulator.StsSimulator`) renders, its dots' true 95th-percentile and
    largest displacement in px. The instance attribute shadows the method for this
    benchmark's rig only."""
    render = sensor.render

    def watched(data: Any, mode: str, *args: Any, **kwargs: Any) -> Any:
        image = render(data, mode, *args, **kwargs)
        if mode == "tactile":
            truth = sensor.ground_truth()
            moved = np.linalg.norm(truth["dots_px"] - truth["dots_rest_px"], axis=1)
            if len(moved):
                into.append((float(np.percentile(moved, 95)), float(moved.max())))
        return image

    sensor.render = watched


def measure(cfg: BenchDeformationConfig, scratch: Path) -> dict[str, Any]:
    from backend import store as st
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos
    from sim.sts.config import default_sts_optics
    from sim.tasks import TASKS

    t0 = time.perf_counter()
    tasks = list(cfg.tasks) or list(TASKS)
    store = st.Store.open_in(scratch)
    result: dict[str, Any] = {
        "sts_optics": default_sts_optics(),
        "demos": cfg.demos,
        "seed": cfg.seed,
        "real": {k: list(v) for k, v in REAL.items()},
        "tasks": {},
    }
    try:
        for task in tasks:
            rig = HeadlessRig(store=store)
            motion: list[tuple[float, float]] = []
            watch_dots(rig.backend.twin.sts, motion)  # type: ignore[attr-defined]
            results, true_motion = [], []
            try:
                for seed in range(cfg.seed, cfg.seed + cfg.demos):
                    motion.clear()
                    results += collect_demos(rig, task, [seed])
                    true_motion.append(list(motion))
            finally:
                rig.close()
            demos = []
            for r, truth in zip(results, true_motion, strict=True):
                if r.episode_id is None or r.outcome != "success":
                    continue
                steps = st.get_steps(store, episode_id=r.episode_id, images=True, cameras=("sts",))
                figures = episode_deformation(steps, truth)
                if figures is not None:
                    demos.append(figures)
            row: dict[str, Any] = {
                "demos": len(demos),
                "failed": len(results) - len(demos),
                "markers": _span([d["markers"] for d in demos]),
                "pitch_px": _span([d["pitch_px"] for d in demos]),
                "p95_pitch": _span([d["p95_pitch"] for d in demos]),
                "max_pitch": _span([d["max_pitch"] for d in demos]),
                "true_p95_pitch": _span([d.get("true_p95_pitch") for d in demos]),
                "true_max_pitch": _span([d.get("true_max_pitch") for d in demos]),
                "unmatched": _span([d.get("unmatched") for d in demos]),
                "flag_lag": _span([d.get("flag_lag") for d in demos]),
                "flag_lag_median": _median([d.get("flag_lag") for d in demos]),
                "flag_early": sum(d.get("flag_early", 0) for d in demos),
                "shear_corr": [
                    _mean([(d.get("shear_corr") or [None, None])[i] for d in demos])
                    for i in range(2)
                ],
            }
            row["in_band"] = targets(row)
            result["tasks"][task] = row
            log.info("bench deformation: %s done", task)
    finally:
        store.close()
    result["wall_s"] = round(time.perf_counter() - t0, 1)
    return result


def _fmt(span: list[float] | None, spec: str) -> str:
    if span is None:
        return "-"
    lo, hi = (format(v, spec) for v in span)
    return lo if lo == hi else f"{lo}-{hi}"


def _table(result: dict[str, Any]) -> str:
    real = result["real"]
    lines = [
        f"STS optics {result['sts_optics']!r}, {result['demos']} scripted demos per task "
        f"from seed {result['seed']} (ranges over demos; * outside the real sensor's band)",
        f"{'task':<16}{'markers':>9}{'pitch px':>11}{'p95 pitch':>12}{'max pitch':>12}"
        f"{'unmatched':>12}{'shear corr x/y':>16}{'true p95 / max':>24}"
        f"{'flag lag':>10}",
    ]
    for task, row in result["tasks"].items():
        band = row["in_band"]

        def mark(key: str, text: str, band=band) -> str:
            return text + ("*" if band.get(key) is False else "")

        corr = "/".join("-" if c is None else f"{c:.2f}" for c in row["shear_corr"])
        unmatched = row["unmatched"]
        um = "-" if unmatched is None else _fmt([100 * u for u in unmatched], ".0f") + " %"
        lines.append(
            f"{task:<16}{mark('markers', _fmt(row['markers'], '.0f')):>9}"
            f"{mark('pitch_px', _fmt(row['pitch_px'], '.2f')):>11}"
            f"{mark('p95_pitch', _fmt(row['p95_pitch'], '.2f')):>12}"
            f"{mark('max_pitch', _fmt(row['max_pitch'], '.2f')):>12}{um:>12}{corr:>16}"
            f"{_fmt(row['true_p95_pitch'], '.2f') + ' / ' + _fmt(row['true_max_pitch'], '.2f'):>24}"
            f"{_fmt(row['flag_lag'], '.0f'):>10}"
            + (
                f"  ({row['flag_early']} frames flagged before the touch)"
                if row["flag_early"]
                else ""
            )
            + (f"  ({row['failed']} demos failed)" if row["failed"] else "")
        )
    lines.append(
        f"{'real STS':<16}{_fmt(real['markers'], '.0f'):>9}{_fmt(real['pitch_px'], '.1f'):>11}"
        f"{_fmt(real['p95_pitch'], '.2f'):>12}{'<= 0.7':>12}"
        f"{_fmt([100 * u for u in real['unmatched']], '.0f') + ' %':>12}"
    )
    lines.append(
        f"bands: p95 {P95_BAND[0]}-{P95_BAND[1]} pitch, largest <= {MAX_PITCH} pitch, "
        f"markers and pitch within {COUNT_TOLERANCE:.0%} of the real sensor's; flag lag: "
        "steps from the true first touch to the STS contact flag"
    )
    lines.append(f"wall {result['wall_s']:.0f} s")
    return "\n".join(lines)


def run(cfg: BenchDeformationConfig) -> int:
    from backend.workflows.store_bench import run_in_scratch

    return run_in_scratch(cfg, "deformation", measure, _table)
