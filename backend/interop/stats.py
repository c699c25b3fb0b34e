"""Feature statistics as LeRobot keeps them: min, max, mean, std, count and quantiles.

Per numeric feature the statistics run over frames (axis 0), one value per dimension.
Per camera they run over pixels, one value per RGB channel, of images scaled to [0, 1],
shaped (3, 1, 1) so that they broadcast over (3, H, W) images; every 4th frame and every
4th pixel row and column is sampled (the statistics only normalise inputs).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
STAT_NAMES = ("min", "max", "mean", "std", "count", *QUANTILES)


def feature_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """(N, *shape) values -> each statistic of shape ``shape`` (count: (1,))."""
    x = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
    shape = np.asarray(values).shape[1:] or (1,)
    out = {
        "min": x.min(axis=0),
        "max": x.max(axis=0),
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
    }
    for name, q in QUANTILES.items():
        out[name] = np.quantile(x, q, axis=0)
    out = {k: val.reshape(shape) for k, val in out.items()}
    out["count"] = np.array([len(x)])
    return out


def image_stats(frames: np.ndarray) -> dict[str, np.ndarray]:
    """(T, H, W, 3) uint8 -> per-channel statistics of shape (3, 1, 1), values in [0, 1]."""
    sample = frames[::4, ::4, ::4].reshape(-1, 3).astype(np.float64) / 255.0
    stats = feature_stats(sample)
    out = {k: val.reshape(3, 1, 1) for k, val in stats.items() if k != "count"}
    out["count"] = np.array([len(frames)])
    return out


def aggregate(per_episode: Sequence[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Combine episodes' statistics of one feature: exact min, max, mean, std and count;
    quantiles as the count-weighted mean of the episodes' quantiles (an approximation)."""
    counts = np.array([float(s["count"][0]) for s in per_episode])
    w = counts / counts.sum()
    means = np.stack([s["mean"] for s in per_episode])
    mean = np.tensordot(w, means, axes=1)
    second = np.tensordot(
        w, np.stack([s["std"] ** 2 + s["mean"] ** 2 for s in per_episode]), axes=1
    )
    out = {
        "min": np.min(np.stack([s["min"] for s in per_episode]), axis=0),
        "max": np.max(np.stack([s["max"] for s in per_episode]), axis=0),
        "mean": mean,
        "std": np.sqrt(np.maximum(second - mean**2, 0.0)),
        "count": np.array([int(counts.sum())]),
    }
    for name in QUANTILES:
        out[name] = np.tensordot(w, np.stack([s[name] for s in per_episode]), axes=1)
    return out


def to_json(stats: dict[str, np.ndarray]) -> dict[str, Any]:
    return {k: np.asarray(val).tolist() for k, val in stats.items()}
