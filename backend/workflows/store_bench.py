"""``sts-studio bench store``: how long recording a step and reading an episode take.

record_ms_per_step: one 10 Hz step (signals, a 212 x 120 wrist frame as
JPEG and a 212 x 120 STS frame as PNG): encode + insert + commit, mean over
an episode. read_episode_ms: read every step of an episode with all frames
decoded (median of repeats). bytes_per_step: the episode's frames and signals
on disk (the database file's growth while it was recorded) per step, and
episode_bytes the same for a 120-step episode. Targets (2-core machine, DESIGN.md
section 7 and issue 16): record <= 5 ms, read <= 30 ms, a 120-step episode with
both cameras <= 0.5 MB. The STS frames are twin-like (sensor noise 1.5 grey levels,
then a 0.6 px blur, as the twin draws them) unless --sts-noise says otherwise: a
noise-free frame compresses 5x better and would flatter the store. The database is
a scratch file under the data folder, removed afterwards unless --keep.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import statistics
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from sim.configs import ConfigError
from sim.host import HostWatch, describe

log = logging.getLogger(__name__)

TARGETS = {"record_ms_per_step": 5.0, "read_episode_ms": 30.0, "episode_bytes": 500_000}
EPISODE_STEPS = 120


@dataclass
class BenchStoreConfig:
    steps: int = field(default=120, metadata={"help": "steps per episode (120 = 12 s at 10 Hz)"})
    repeats: int = field(default=5, metadata={"help": "timed reads of the episode"})
    wrist_format: Literal["jpeg", "png", "zstd"] = field(
        default="jpeg", metadata={"help": "wrist frame encoding"}
    )
    sts_format: Literal["zstd", "png"] = field(
        default="zstd", metadata={"help": "STS frame encoding (both lossless)"}
    )
    jpeg_quality: int = field(default=90, metadata={"help": "wrist JPEG quality 1..100"})
    png_compression: int = field(default=1, metadata={"help": "PNG compression level 0..9"})
    png_min_saving: float = field(
        default=0.2, metadata={"help": "store a PNG uncompressed if deflate saves less (0: never)"}
    )
    sts_noise: float = field(
        default=1.5, metadata={"help": "sensor noise std added to STS frames (grey levels)"}
    )
    frames: Literal["synthetic", "twin"] = field(
        default="synthetic",
        metadata={
            "help": "synthetic (deterministic, instant) or twin: the frames of scripted demos "
            "recorded on the twin first (a few seconds)"
        },
    )
    data: Path | None = field(
        default=None, metadata={"help": "data folder (default: $STS_STUDIO_DATA)"}
    )
    keep: bool = field(default=False, metadata={"help": "keep the scratch database"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if not 1 <= self.steps <= 10_000:
            raise ConfigError(f"--steps {self.steps}: must be in 1..10000")
        if not 1 <= self.repeats <= 100:
            raise ConfigError(f"--repeats {self.repeats}: must be in 1..100")
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"--jpeg-quality {self.jpeg_quality}: must be in 1..100")
        if not 0 <= self.png_compression <= 9:
            raise ConfigError(f"--png-compression {self.png_compression}: must be in 0..9")
        if not 0.0 <= self.png_min_saving < 1.0:
            raise ConfigError(f"--png-min-saving {self.png_min_saving}: must be in [0, 1)")
        if not 0 <= self.sts_noise <= 50:
            raise ConfigError(f"--sts-noise {self.sts_noise}: must be in 0..50")


def measure(config: BenchStoreConfig, folder: Path) -> dict[str, Any]:
    """Record one episode and read it back in a fresh store in ``folder``; return the figures."""
    from backend import store as st
    from backend.workflows.bench_frames import sts_frame, wrist_frame

    if config.frames == "twin":
        wrist, sts = twin_frames(config.steps, folder / "twin")
    else:
        wrist = [wrist_frame(i) for i in range(config.steps)]
        sts = [sts_frame(i, noise=config.sts_noise) for i in range(config.steps)]
    pose = [0.45, 0.02, 0.31, 0.0, 1.0, 0.0, 0.0]
    joints = [0.0, -0.4, 0.0, -2.1, 0.0, 1.9, 0.8]
    with st.Store.open(
        folder / st.DEFAULT_FILE_NAME,
        wrist_format=config.wrist_format,
        sts_format=config.sts_format,
        wrist_jpeg_quality=config.jpeg_quality,
        png_compression=config.png_compression,
        png_min_saving=config.png_min_saving,
    ) as store:

        def episode(n: int) -> tuple[int, list[float]]:
            ep = st.begin_episode(
                store, kind="raw", task="FlatHandleOpen", start_joints=joints, start_tool_pose=pose
            )
            times = []
            for i in range(n):
                t0 = time.perf_counter()
                st.append_step(
                    store,
                    episode_id=ep.id,
                    t=0.1 * i,
                    measured_pose=pose,
                    desired_pose=pose,
                    action=[0.001 * i, 0.0, -0.002, 0.0, 0.0, 0.01, 1.0],
                    joints=joints,
                    sts_mode="tactile",
                    mode_label="tactile",
                    wrench=[0.1 * i, -0.05, 2.0 + 0.01 * i, 0.003],
                    contact=i > 10,
                    ground_truth={"contact": i > 10, "door_angle": 0.01 * i, "door_speed": 0.1},
                    images={"wrist": wrist[i], "sts": sts[i]},
                )
                times.append((time.perf_counter() - t0) * 1000)
            st.finish_episode(store, episode_id=ep.id, outcome="success")
            return ep.id, times

        episode(min(5, config.steps))  # warm-up: caches, first-use costs
        store.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        before = _pages_used(store)
        episode_id, record_ms = episode(config.steps)
        store.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        bytes_per_step = (_pages_used(store) - before) / config.steps
        reads, signal_reads, frame_reads = [], [], []
        for _ in range(config.repeats):
            t0 = time.perf_counter()
            steps = st.get_steps(store, episode_id=episode_id, images=True)
            reads.append((time.perf_counter() - t0) * 1000)
            assert len(steps) == config.steps and len(steps[-1].images) == 2
            t0 = time.perf_counter()
            st.get_steps(store, episode_id=episode_id)
            signal_reads.append((time.perf_counter() - t0) * 1000)
            t0 = time.perf_counter()
            st.get_frame(store, episode_id=episode_id, index=config.steps // 2, camera="sts")
            frame_reads.append((time.perf_counter() - t0) * 1000)
        sizes = store.db.execute(
            "SELECT camera, avg(length(data)) FROM frames WHERE episode_id = ? GROUP BY camera",
            (episode_id,),
        ).fetchall()
    record_sorted = sorted(record_ms)
    return {
        "record_ms_per_step": round(statistics.fmean(record_ms), 3),
        "record_ms_p95": round(record_sorted[int(0.95 * (len(record_sorted) - 1))], 3),
        "record_ms_max": round(record_sorted[-1], 3),
        "read_episode_ms": round(statistics.median(reads), 3),
        "read_signals_ms": round(statistics.median(signal_reads), 3),
        "get_frame_ms": round(statistics.median(frame_reads), 3),
        **{f"{cam}_frame_bytes": int(size) for cam, size in sizes},
        "bytes_per_step": int(bytes_per_step),
        "episode_bytes": int(bytes_per_step * EPISODE_STEPS),
        "steps": config.steps,
        "db_bytes": sum(p.stat().st_size for p in folder.iterdir() if p.is_file()),
    }


def twin_frames(steps: int, folder: Path) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(wrist, STS) frames, ``steps`` of each, from scripted GlassKnobOpen demos recorded on
    the twin through the rig into a scratch store in ``folder`` (both cameras lossless
    there, so that the bench encodes the frames as rendered)."""
    from backend import store as st
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos

    wrist: list[np.ndarray] = []
    sts: list[np.ndarray] = []
    with st.Store.open_in(folder, wrist_format="zstd") as store:
        rig = HeadlessRig(store=store)
        try:
            for seed in range(20):
                if len(sts) >= steps:
                    break
                (result,) = collect_demos(rig, "GlassKnobOpen", range(seed, seed + 1))
                if result.episode_id is None:
                    continue  # a demo the twin failed
                for step in st.get_steps(store, episode_id=result.episode_id, images=True):
                    w, f = step.images.get("wrist"), step.images.get("sts")
                    if isinstance(w, np.ndarray) and isinstance(f, np.ndarray):
                        wrist.append(w)
                        sts.append(f)
            if len(sts) < steps:
                raise RuntimeError(f"20 scripted demos gave {len(sts)} of {steps} frames")
        finally:
            rig.close()
    return wrist[:steps], sts[:steps]


def _pages_used(store: Any) -> int:
    """Bytes of the database's pages in use (the file less its free pages)."""
    count = store.db.execute("PRAGMA page_count").fetchone()[0]
    free = store.db.execute("PRAGMA freelist_count").fetchone()[0]
    size = store.db.execute("PRAGMA page_size").fetchone()[0]
    return int((count - free) * size)


@contextlib.contextmanager
def scratch_folder(data: Path | None, name: str, *, keep: bool = False) -> Iterator[Path]:
    """An empty ``<data>/bench/<name>-<pid>`` folder (data: the data folder, default
    ``$STS_STUDIO_DATA``), removed afterwards unless ``keep``."""
    from backend.datadir import default_data_dir

    base = data if data is not None else default_data_dir()
    folder = base / "bench" / f"{name}-{os.getpid()}"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    try:
        yield folder
    finally:
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)


def run_in_scratch(
    cfg: Any,
    name: str,
    measure: Callable[[Any, Path], dict[str, Any]],
    table: Callable[[dict[str, Any]], str],
) -> int:
    """A benchmark's ``run``: ``measure(cfg, folder)`` in a scratch folder of
    ``cfg.data`` (see :func:`scratch_folder`), then its table, and with ``cfg.json`` the
    result as one JSON object on the last line."""
    with scratch_folder(cfg.data, name) as scratch, HostWatch() as host:
        result = measure(cfg, scratch)
    result["machine"] = host.facts()
    print(table(result))
    print(describe(result["machine"]))
    if cfg.json:
        print(json.dumps(result))
    return 0


def run(config: BenchStoreConfig) -> int:
    with scratch_folder(config.data, "store", keep=config.keep) as folder, HostWatch() as host:
        figures = measure(config, folder)
    figures["config"] = {
        k: (str(val) if isinstance(val, Path) else val) for k, val in asdict(config).items()
    }
    figures["targets"] = TARGETS
    figures["machine"] = host.facts()
    figures["meets_targets"] = all(figures[k] <= limit for k, limit in TARGETS.items())
    rows = [
        (k, figures[k], TARGETS.get(k))
        for k in figures
        if k not in ("config", "targets", "meets_targets", "machine")
    ]
    print(f"{'figure':<22}{'value':>12}  target")
    for k, val, target in rows:
        print(f"{k:<22}{val:>12}  {'<= ' + str(target) if target is not None else ''}")
    print(f"meets targets: {'yes' if figures['meets_targets'] else 'NO'}")
    print(describe(figures["machine"]))
    if config.json:
        print(json.dumps(figures))
    return 0
