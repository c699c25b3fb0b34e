"""A recorded STS stream run through the pipeline as the rig runs it, summarised.

The review tab shows these figures for an episode's STS camera; they compare the
twin's simulated sensor with real recordings (DESIGN.md section 4). This sits above
:mod:`backend.sts.processor` and :mod:`backend.sts.statistics`, which know nothing of it.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

import numpy as np

from backend.sts.config import StsConfig, preset_for_size
from backend.sts.processor import StsProcessor, StsReading
from backend.sts.statistics import summarise


def reprocess(
    frames: Iterable[tuple[str, np.ndarray, np.ndarray | None]],
    config: StsConfig | None = None,
) -> Iterator[StsReading | None]:
    """Run a recorded STS stream through the pipeline as the rig did; one reading per
    frame (None for a visual frame).

    ``frames`` are (mode, (H, W, 3) uint8 image, restart) in order, ``restart`` being a
    step's stored ``sts_reference`` (:class:`backend.store.Step`): the (M, 2) px markers
    the live tracker restarted from before that frame, (0, 2) when it waited for a
    reference frame, None when it went on. With the references an episode recorded
    (schema 4 on), the readings are the live ones exactly, because the live tracker's
    reference was taken before the recording began and is not in the frames. Without
    them (older episodes), tactile frames are processed as the rig would from scratch:
    the first tactile frame after a visual stretch becomes the reference.
    ``config``: the sensor's :class:`backend.sts.config.StsConfig` (default: the preset
    of the frames' size).
    """
    proc: StsProcessor | None = None
    recorded: bool | None = None  # whether the stream carries its references
    last_mode = ""
    for mode, image, restart in frames:
        if mode != "tactile":
            last_mode = mode
            yield None
            continue
        if proc is None:
            if config is None:
                config = preset_for_size((int(image.shape[1]), int(image.shape[0])))
            proc = StsProcessor(config)
        if recorded is None:
            recorded = restart is not None
        if recorded and restart is not None:
            markers = np.asarray(restart, dtype=np.float64).reshape(-1, 2)
            proc.reset(markers if len(markers) else None)
        elif not recorded and last_mode not in ("", "tactile"):
            proc.reset()
        last_mode = mode
        yield proc.process(image)


def recording_deformation(
    frames: Iterable[tuple[str, np.ndarray, np.ndarray | None]], config: StsConfig | None = None
) -> dict[str, Any]:
    """:func:`backend.sts.statistics.summarise` of a recorded STS stream.

    ``frames`` as for :func:`reprocess` (visual ones are skipped).

    Returns the summary plus ``tactile_frames`` and ``reference_markers`` (the last
    reference's count, 0 if none was found).
    """
    rows: list[dict[str, Any]] = []
    last: StsReading | None = None
    for reading in reprocess(frames, config):
        if reading is None:
            continue
        last = reading
        stats = reading.deformation
        rows.append({"contact": reading.contact, "deformation": stats and stats.to_dict()})
    out = summarise(rows)
    out["tactile_frames"] = len(rows)
    out["reference_markers"] = 0 if last is None or not last.has_reference else len(last.reference)
    return out
