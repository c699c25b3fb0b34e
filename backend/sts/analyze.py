"""``sts-studio sts analyze PATH``: run the STS pipeline over a recording.

Prints a table of per-frame marker counts, F~, the contact flag and how far the
markers moved (:mod:`backend.sts.statistics`: reference pitch, median / 95th-percentile
/ largest displacement in px and pitches, unmatched share); the summary aggregates
those over the contact frames. With ``--json`` the last stdout line is one JSON object
``{"frames": [...], "summary": {...}}``. Without ``--sensor`` or ``--config`` the
preset whose image size is the recording's is used. Bad input exits 2 with a message
naming what is valid.
"""

from __future__ import annotations

import itertools
import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from backend.sts.config import StsConfig, preset, preset_for_size
from backend.sts.errors import FrameFormatError, StsError
from backend.sts.frames import VALID_SOURCES, iter_frames, read_homography, read_image
from backend.sts.processor import StsProcessor, StsReading
from backend.sts.statistics import summarise
from sim.configs import ConfigError

#: Names of :data:`backend.sts.config.PRESETS` offered on the command line.
SensorName = Literal["sim", "real"]


@dataclass(frozen=True)
class AnalyzeConfig:
    path: Path = field(
        metadata={"positional": True, "help": f"the recording: {VALID_SOURCES}"},
    )
    reference: Path | None = field(
        default=None,
        metadata={"help": "no-contact tactile image to use as reference (default: first frame)"},
    )
    homography: Path | None = field(
        default=None, metadata={"help": "JSON 3x3 homography, raw px -> rectified px"}
    )
    sensor: SensorName | None = field(
        default=None,
        metadata={
            "help": "sensor preset: sim (212x120) or real (160x120); default: the one whose "
            "size is the recording's"
        },
    )
    config: Path | None = field(
        default=None, metadata={"help": "JSON StsConfig file (overrides --sensor)"}
    )
    resize: bool = field(
        default=False, metadata={"help": "resize frames of another size to the sensor's size"}
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def sts_config(self, frame_size: tuple[int, int] | None = None) -> StsConfig:
        """The pipeline config these options describe; ``frame_size`` (width, height) px
        of the recording picks the preset when neither ``sensor`` nor ``config`` is set."""
        if self.config is not None:
            try:
                cfg = StsConfig.from_json(Path(self.config).read_text())
            except OSError as exc:
                raise ConfigError(f"cannot read STS config file {self.config}: {exc}") from exc
        elif self.sensor is not None:
            cfg = preset(self.sensor)
        else:
            cfg = preset_for_size(frame_size, resize=self.resize)
        changes: dict[str, Any] = {}
        if self.homography is not None:
            changes["homography"] = read_homography(self.homography)
        if self.resize:
            changes["resize"] = True
        return cfg.replace(**changes) if changes else cfg


def _stats(values: list[int]) -> dict[str, float]:
    if not values:
        return {"min": 0, "median": 0, "max": 0}
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def analyze(config: AnalyzeConfig) -> dict[str, Any]:
    """Process the recording; returns ``{"frames": [...], "summary": {...}}``.

    Raises StsError (RecordingError, FrameFormatError, TooFewMarkersError) on bad input.
    """
    frames = iter_frames(config.path)
    reference_image = None if config.reference is None else read_image(config.reference)
    first = next(frames)  # iter_frames raises RecordingError rather than yield nothing
    sized = reference_image if reference_image is not None else first[1]
    cfg = config.sts_config((int(sized.shape[1]), int(sized.shape[0])))
    proc = StsProcessor(cfg)
    reference_source = "first frame"
    if reference_image is not None:
        proc.set_reference(reference_image)
        reference_source = str(config.reference)
    rows: list[dict[str, Any]] = []
    readings: list[StsReading] = []
    for index, (name, frame) in enumerate(itertools.chain([first], frames)):
        try:
            if proc.waiting_for_reference:
                proc.set_reference(frame)
            reading = proc.process(frame)
        except FrameFormatError as exc:
            raise StsError(
                f"frame {index} ({name}): {exc}. Valid here: --sensor sim (212x120), "
                "--sensor real (160x120), --config FILE (a JSON StsConfig), or --resize"
            ) from exc
        except StsError as exc:
            hint = "" if config.reference else "; pass --reference IMAGE of an untouched frame"
            raise StsError(f"frame {index} ({name}): {exc}{hint}") from exc
        row = {"name": name, **reading.summary()}
        rows.append(row)
        readings.append(reading)
    ref = proc.reference_markers
    wrenches = np.array([r.wrench for r in readings]).reshape(-1, 4)
    summary = {
        "source": str(config.path),
        "frames": len(rows),
        "reference": reference_source,
        "reference_markers": 0 if ref is None else len(ref),
        "markers": _stats([r["markers"] for r in rows]),
        "tracked": _stats([r["tracked"] for r in rows]),
        "max_abs_wrench": np.abs(wrenches).max(axis=0).tolist(),
        "contact_fraction": float(np.mean([r["contact"] for r in rows])) if rows else 0.0,
        "pitch_px": float(readings[-1].pitch_px) if readings else 0.0,
        "deformation": summarise(rows),
        "processing_ms_median": (
            float(np.median([r.processing_ms for r in readings])) if readings else 0.0
        ),
        "config": cfg.to_dict(),
    }
    return {"frames": rows, "summary": summary}


def _table(result: dict[str, Any]) -> str:
    lines = [
        f"{'frame':>5} {'name':<24} {'markers':>7} {'tracked':>7} {'Fx px':>8} {'Fy px':>8} "
        f"{'Fz':>8} {'tau_z px':>8} contact {'p95 px':>7} {'max px':>7} {'p95/pt':>6} "
        f"{'unmatch':>7}"
    ]
    for i, row in enumerate(result["frames"]):
        fx, fy, fz, tz = row["wrench"]
        d = row["deformation"]
        stats = (
            f"{d['disp_p95_px']:>7.2f} {d['disp_max_px']:>7.2f} {d['disp_p95_pitch']:>6.2f} "
            f"{d['unmatched']:>7.0%}"
            if d
            else f"{'-':>7} {'-':>7} {'-':>6} {'-':>7}"
        )
        lines.append(
            f"{i:>5} {row['name'][:24]:<24} {row['markers']:>7} {row['tracked']:>7} "
            f"{fx:>8.3f} {fy:>8.3f} {fz:>8.4f} {tz:>8.3f} "
            f"{'yes' if row['contact'] else 'no':<7} {stats}"
        )
    s = result["summary"]
    d = s["deformation"]
    if d["contact_frames"]:
        lines.append(
            f"in {d['contact_frames']} contact frames (pitch {d['pitch_px']:.2f} px): "
            f"p95 displacement median {d['disp_p95_px']['median']:.2f} px = "
            f"{d['disp_p95_pitch']['median']:.2f} pitch (up to {d['disp_p95_pitch']['max']:.2f}), "
            f"largest {d['disp_max_px']['max']:.2f} px = {d['disp_max_pitch']['max']:.2f} pitch, "
            f"unmatched median {d['unmatched']['median']:.0%}"
        )
    else:
        lines.append("no contact frames: no deformation statistics")
    lines.append(
        f"{s['frames']} frames, {s['reference_markers']} reference markers "
        f"(reference: {s['reference']}), markers min/median/max "
        f"{s['markers']['min']}/{s['markers']['median']}/{s['markers']['max']}, "
        f"max |F~| = {', '.join(f'{v:.4g}' for v in s['max_abs_wrench'])}, "
        f"contact {s['contact_fraction']:.0%} of frames, "
        f"{s['processing_ms_median']:.2f} ms/frame median"
    )
    return "\n".join(lines)


def run(config: AnalyzeConfig) -> int:
    """Entry point of ``sts-studio sts analyze``; bad input raises ConfigError (exit 2)."""
    try:
        result = analyze(config)
    except StsError as exc:
        raise ConfigError(str(exc)) from exc
    print(json.dumps(result) if config.json else _table(result))
    return 0
