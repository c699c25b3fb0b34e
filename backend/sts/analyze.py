"""``sts-studio sts analyze PATH``: run the STS pipeline over a recording.

Prints a table of per-frame marker counts, F~ and the contact flag; with
``--json`` the last stdout line is one JSON object ``{"frames": [...],
"summary": {...}}``. Bad input exits 2 with a message naming what is valid.
"""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from backend.sts.config import StsConfig, preset
from backend.sts.errors import FrameFormatError, StsError
from backend.sts.frames import VALID_SOURCES, iter_frames, read_homography, read_image
from backend.sts.processor import StsProcessor, StsReading
from studio.configs import ConfigError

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
    sensor: SensorName = field(
        default="sim", metadata={"help": "sensor preset: sim (212x120) or real (160x120)"}
    )
    config: Path | None = field(
        default=None, metadata={"help": "JSON StsConfig file (overrides --sensor)"}
    )
    resize: bool = field(
        default=False, metadata={"help": "resize frames of another size to the sensor's size"}
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def sts_config(self) -> StsConfig:
        """The pipeline config these options describe."""
        if self.config is not None:
            try:
                cfg = StsConfig.from_json(Path(self.config).read_text())
            except OSError as exc:
                raise ConfigError(f"cannot read STS config file {self.config}: {exc}") from exc
        else:
            cfg = preset(self.sensor)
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
    cfg = config.sts_config()
    proc = StsProcessor(cfg)
    reference_source = "first frame"
    if config.reference is not None:
        proc.set_reference(read_image(config.reference))
        reference_source = str(config.reference)
    rows: list[dict[str, Any]] = []
    readings: list[StsReading] = []
    for index, (name, frame) in enumerate(iter_frames(config.path)):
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
        "processing_ms_median": (
            float(np.median([r.processing_ms for r in readings])) if readings else 0.0
        ),
        "config": cfg.to_dict(),
    }
    return {"frames": rows, "summary": summary}


def _table(result: dict[str, Any]) -> str:
    lines = [
        f"{'frame':>5} {'name':<24} {'markers':>7} {'tracked':>7} {'Fx px':>8} {'Fy px':>8} "
        f"{'Fz':>8} {'tau_z px':>8} contact"
    ]
    for i, row in enumerate(result["frames"]):
        fx, fy, fz, tz = row["wrench"]
        lines.append(
            f"{i:>5} {row['name'][:24]:<24} {row['markers']:>7} {row['tracked']:>7} "
            f"{fx:>8.3f} {fy:>8.3f} {fz:>8.4f} {tz:>8.3f} {'yes' if row['contact'] else 'no'}"
        )
    s = result["summary"]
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
