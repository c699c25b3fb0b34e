"""Timing helpers for ``sts-studio bench sensor`` (written by others; this is what it calls)."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from backend.sts.config import StsConfig
from backend.sts.processor import StsProcessor


def time_processing(
    frames: Sequence[np.ndarray],
    config: StsConfig | None = None,
    reference: np.ndarray | None = None,
    warmup: int = 1,
) -> float:
    """Median wall time (ms) of :meth:`StsProcessor.process` per frame.

    frames: (H, W, 3) uint8 tactile frames, processed in order (a press
    sequence times tracking as used). reference: a no-contact frame or its
    (M, 2) px markers; default ``frames[0]``. ``warmup`` frames are processed
    first and not timed. Setting the reference is not timed.
    """
    if not frames:
        raise ValueError("time_processing needs at least one frame")
    proc = StsProcessor(config, reference=frames[0] if reference is None else reference)
    for frame in frames[:warmup]:
        proc.process(frame)
    proc.reset(proc.reference_markers)
    times = []
    for frame in frames:
        t0 = time.perf_counter()
        proc.process(frame)
        times.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(times))


#: The benchmark's name for the same figure.
processing_ms = time_processing
