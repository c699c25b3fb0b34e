"""A recorded STS stream run through the pipeline as the rig runs it, summarised.

The review tab shows these figures for an episode's STS camera; they compare the
twin's simulated sensor with real recordings (DESIGN.md section 4). This sits above
:mod:`backend.sts.processor` and :mod:`backend.sts.statistics`, which know nothing of it.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from backend.sts.config import StsConfig, preset_for_size
from backend.sts.processor import StsProcessor
from backend.sts.statistics import summarise


def recording_deformation(
    frames: Iterable[tuple[str, np.ndarray]], config: StsConfig | None = None
) -> dict[str, Any]:
    """:func:`backend.sts.statistics.summarise` of a recorded STS stream.

    ``frames`` are (mode, (H, W, 3) uint8 image) in order; tactile frames are processed
    from scratch as the rig does (a new reference after each visual stretch), visual ones
    skipped. ``config``: the sensor's :class:`backend.sts.config.StsConfig` (default: the
    preset of the frames' size).

    Returns the summary plus ``tactile_frames`` and ``reference_markers`` (the last
    reference's count, 0 if none was found).
    """
    proc: StsProcessor | None = None
    rows: list[dict[str, Any]] = []
    last_mode = ""
    for mode, image in frames:
        if mode != "tactile":
            last_mode = mode
            continue
        if proc is None:
            if config is None:
                config = preset_for_size((int(image.shape[1]), int(image.shape[0])))
            proc = StsProcessor(config)
        elif last_mode != "tactile":
            proc.reset()
        last_mode = mode
        reading = proc.process(image)
        stats = reading.deformation
        rows.append({"contact": reading.contact, "deformation": stats and stats.to_dict()})
    out = summarise(rows)
    out["tactile_frames"] = len(rows)
    ref = None if proc is None else proc.reference_markers
    out["reference_markers"] = 0 if ref is None else len(ref)
    return out
