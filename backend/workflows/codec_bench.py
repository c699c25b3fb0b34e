"""``sts-studio bench codecs``: which frame codec each camera gets, by the numbers.

For every candidate codec, on the frames of real twin episodes (scripted raw demos
recorded through the rig into a scratch store, or ``--episodes`` of an existing store):
size per frame, encode ms per frame, decode ms per episode (one camera), PSNR, and,
for the STS camera, the error of the STS pipeline run on the decoded frames against the
same pipeline run on the frames as rendered ("live"; the store keeps STS frames
lossless today, so its frames are the rendered ones bit for bit).

F~ error: over the episode's contact steps (the live contact flag), per axis
(Fx, Fy, Fz, tau_z), ``|F~_decoded - F~_live|`` as a percentage of that axis' full
scale in the episode (its largest ``|F~_live|``): the mean and the 95th percentile.
The STS camera's requirement (DESIGN.md section 7) is F~ within 1 %.

The reference row, ``noise-redraw``: the same scripted demos taught again on a twin whose
STS camera draws other noise of the same level (``TwinConfig.sts_noise_seed``; the
physics, checked pose by pose, is the same), its F~ against the live one in the same
terms. It is how far the camera's noise alone moves F~, the scale a codec's error is
to be read against: a second camera of the same model differs from the first by that
much.

The store's own encodings come first (``store-zstd``, its default for STS frames, and
``store-png``). Other per-frame candidates are what a browser shows as it is (PNG, WebP,
JPEG, AVIF through OpenCV); per-episode video candidates (FFV1, H.264, AV1 through PyAV) encode the whole
episode as one stream, so their encode time per frame is the total over the steps and
a single frame costs decoding from the stream's start.
"""

from __future__ import annotations

import io
import logging
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from backend.store.images import LOSSLESS
from sim.configs import ConfigError

log = logging.getLogger(__name__)

AXES = ("Fx", "Fy", "Fz", "tau_z")
_S444 = [cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444]


@dataclass(frozen=True)
class FrameCodec:
    """A per-frame codec: OpenCV extension and parameters (frames in RGB)."""

    name: str
    ext: str
    params: tuple[int, ...]

    def encode(self, frames: Sequence[np.ndarray]) -> list[bytes]:
        out = []
        for f in frames:
            ok, buf = cv2.imencode(self.ext, cv2.cvtColor(f, cv2.COLOR_RGB2BGR), list(self.params))
            if not ok:
                raise RuntimeError(f"OpenCV could not encode {self.name}")
            out.append(buf.tobytes())
        return out

    def decode(self, blobs: Sequence[bytes]) -> list[np.ndarray]:
        from backend.store.images import decode

        return [decode(b) for b in blobs]  # OpenCV reads PNG, JPEG, WebP and AVIF alike


@dataclass(frozen=True)
class StoreCodec:
    """A frame as the store encodes it (:func:`backend.store.images.encode`): its own
    zstd layout, or PNG as the store writes it."""

    name: str
    format: str

    def encode(self, frames: Sequence[np.ndarray]) -> list[bytes]:
        from backend.store.images import encode

        return [encode(f, self.format).data for f in frames]  # type: ignore[arg-type]

    def decode(self, blobs: Sequence[bytes]) -> list[np.ndarray]:
        from backend.store.images import decode

        return [decode(b) for b in blobs]


@dataclass(frozen=True)
class VideoCodec:
    """A per-episode stream through PyAV: codec, pixel format, encoder options."""

    name: str
    codec: str
    pix_fmt: str
    options: tuple[tuple[str, str], ...] = ()

    def encode(self, frames: Sequence[np.ndarray]) -> list[bytes]:
        import av

        buf = io.BytesIO()
        with av.open(buf, "w", format="matroska") as out:
            stream = out.add_stream(self.codec, rate=10)
            assert isinstance(stream, av.VideoStream)
            stream.width, stream.height = frames[0].shape[1], frames[0].shape[0]
            stream.pix_fmt = self.pix_fmt
            stream.options = dict(self.options)
            for f in frames:
                frame = av.VideoFrame.from_ndarray(f, format="rgb24").reformat(format=self.pix_fmt)
                for packet in stream.encode(frame):
                    out.mux(packet)
            for packet in stream.encode():
                out.mux(packet)
        return [buf.getvalue()]

    def decode(self, blobs: Sequence[bytes]) -> list[np.ndarray]:
        import av

        with av.open(io.BytesIO(blobs[0]), "r") as src:
            return [fr.to_ndarray(format="rgb24") for fr in src.decode(video=0)]


Codec = FrameCodec | StoreCodec | VideoCodec


def candidates() -> list[Codec]:
    """The codecs measured, lossless first."""
    q = cv2.IMWRITE_JPEG_QUALITY
    w, a = cv2.IMWRITE_WEBP_QUALITY, cv2.IMWRITE_AVIF_QUALITY
    none = (cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_NONE)
    out: list[Codec] = [
        StoreCodec("store-zstd", "zstd"),
        StoreCodec("store-png", "png"),
        FrameCodec("png-stored", ".png", (cv2.IMWRITE_PNG_COMPRESSION, 0, *none)),
        FrameCodec("png-deflate1", ".png", (cv2.IMWRITE_PNG_COMPRESSION, 1, *none)),
        FrameCodec("webp-lossless", ".webp", (w, 101)),
        VideoCodec("ffv1-episode", "ffv1", "bgr0"),
        VideoCodec("h264rgb-lossless-episode", "libx264rgb", "rgb24", (("qp", "0"),)),
        FrameCodec("jpeg100-444", ".jpg", (q, 100, *_S444)),
        FrameCodec("jpeg95-444", ".jpg", (q, 95, *_S444)),
        FrameCodec("jpeg95", ".jpg", (q, 95)),
        FrameCodec("jpeg90", ".jpg", (q, 90)),
        FrameCodec("jpeg80", ".jpg", (q, 80)),
        FrameCodec("jpeg75", ".jpg", (q, 75)),
        FrameCodec("webp100", ".webp", (w, 100)),
        FrameCodec("webp90", ".webp", (w, 90)),
        FrameCodec("webp75", ".webp", (w, 75)),
        FrameCodec("avif95", ".avif", (a, 95)),
        FrameCodec("avif75", ".avif", (a, 75)),
        VideoCodec("h264-crf12-episode", "libx264", "yuv444p", (("crf", "12"),)),
        VideoCodec("h264-crf23-episode", "libx264", "yuv420p", (("crf", "23"),)),
        VideoCodec("av1-crf30-episode", "libsvtav1", "yuv420p", (("crf", "30"),)),
    ]
    return out


@dataclass
class BenchCodecsConfig:
    demos: int = field(default=2, metadata={"help": "scripted raw demos to record (twin)"})
    task: str = field(default="GlassKnobOpen", metadata={"help": "task of the demos"})
    episodes: list[int] = field(
        default_factory=list,
        metadata={"help": "use these episodes of the store in --data instead of recording"},
    )
    only: list[str] = field(
        default_factory=list, metadata={"help": "measure only these codecs (default: all)"}
    )
    data: Path | None = field(default=None, metadata={"help": "data folder (with --episodes)"})
    redraw: bool = field(
        default=True,
        metadata={
            "help": "record the demos a second time with another draw of the twin STS "
            "camera's noise, the physics unchanged: a reference row, how far the noise "
            "alone moves F~ (not with --episodes)"
        },
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        if not 1 <= self.demos <= 20:
            raise ConfigError(f"--demos {self.demos}: must be in 1..20")
        names = [c.name for c in candidates()]
        for name in self.only:
            if name not in names:
                raise ConfigError(f"--only {name!r}: unknown codec; valid: {', '.join(names)}")


def live_wrench(
    frames: Sequence[np.ndarray], references: Sequence[np.ndarray | None] | None = None
) -> np.ndarray:
    """(T, 4) F~ of the STS pipeline run on tactile ``frames`` as the rig ran it: from the
    tracker restarts the episode recorded (``references``, each step's ``sts_reference``;
    see :func:`backend.sts.stream.reprocess`), or from the first frame without them."""
    from backend.sts.stream import reprocess

    refs = list(references) if references is not None else [None] * len(frames)
    readings = reprocess(("tactile", f, r) for f, r in zip(frames, refs, strict=True))
    return np.array([r.wrench for r in readings if r is not None], float)


def wrench_error(decoded: np.ndarray, live: np.ndarray, contact: np.ndarray) -> dict[str, Any]:
    """Mean and p95 of ``|decoded - live|`` over contact steps, % of each axis' full scale."""
    scale = np.maximum(np.abs(live).max(axis=0), 1e-12)
    d = np.abs(decoded[contact] - live[contact]) / scale * 100.0
    if not len(d):
        return {"mean_pct": dict.fromkeys(AXES, 0.0), "p95_pct": dict.fromkeys(AXES, 0.0)}
    return {
        "mean_pct": {a: round(float(x), 3) for a, x in zip(AXES, d.mean(axis=0), strict=True)},
        "p95_pct": {
            a: round(float(x), 3) for a, x in zip(AXES, np.percentile(d, 95, axis=0), strict=True)
        },
    }


def _episodes(cfg: BenchCodecsConfig, scratch: Path) -> list[dict[str, Any]]:
    """Each episode's wrist and STS frames (RGB) and live contact flags."""
    from backend import store as st

    if cfg.episodes:
        from backend.datadir import default_data_dir

        store = st.Store.open_in(cfg.data if cfg.data is not None else default_data_dir())
        ids = list(cfg.episodes)
    else:
        from backend.workflows.headless import HeadlessRig
        from backend.workflows.service import collect_demos

        store = st.Store.open_in(scratch)
        rig = HeadlessRig(store=store)
        try:
            results = collect_demos(rig, cfg.task, range(cfg.demos))
        finally:
            rig.close()
        ids = [r.episode_id for r in results if r.episode_id is not None]
    redrawn = _redrawn(cfg, scratch, len(ids)) if cfg.redraw and not cfg.episodes else None
    out: list[dict[str, Any]] = []
    try:
        for episode_id in ids:
            steps = st.get_steps(store, episode_id=episode_id, images=True)
            steps = [s for s in steps if "sts" in s.images and "wrist" in s.images]
            tactile = [s for s in steps if s.sts_mode == "tactile"]
            formats = {
                f for _i, cam, f in st.frame_index(store, episode_id=episode_id) if cam == "sts"
            }
            if formats - set(LOSSLESS):
                log.warning(
                    "episode %d: STS frames stored as %s; F~ error is against those",
                    episode_id,
                    formats,
                )
            ep: dict[str, Any] = {
                "id": episode_id,
                "wrist": [s.images["wrist"] for s in steps],
                "sts": [s.images["sts"] for s in tactile],
                "sts_reference": [s.sts_reference for s in tactile],
                "contact": np.array([s.contact for s in tactile], bool),
            }
            if redrawn is not None and len(out) < len(redrawn):
                other = redrawn[len(out)]
                poses = np.array([s.measured_pose for s in steps])
                if other["poses"].shape == poses.shape and np.array_equal(other["poses"], poses):
                    ep["redraw"] = other
                else:  # pragma: no cover - the twin is deterministic
                    log.warning("episode %d: the redrawn demo moved differently", episode_id)
            out.append(ep)
    finally:
        store.close()
    return out


def _redrawn(cfg: BenchCodecsConfig, scratch: Path, count: int) -> list[dict[str, Any]]:
    """The same scripted demos taught again on a twin whose STS camera draws other noise
    (``TwinConfig.sts_noise_seed``): per demo its measured poses (to check that nothing
    else changed) and its tactile STS frames with their tracker references."""
    from backend import store as st
    from backend.rig.twin_robot import TwinRobot
    from backend.workflows.headless import HeadlessRig
    from backend.workflows.service import collect_demos
    from sim.twin import TwinConfig

    store = st.Store.open_in(scratch / "redraw")
    rig = HeadlessRig(TwinRobot(twin_config=TwinConfig(sts_noise_seed=1)), store=store)
    try:
        results = collect_demos(rig, cfg.task, range(cfg.demos))
        out = []
        for r in results:
            if r.episode_id is None:
                continue
            steps = st.get_steps(store, episode_id=r.episode_id, images=True)
            steps = [s for s in steps if "sts" in s.images and "wrist" in s.images]
            tactile = [s for s in steps if s.sts_mode == "tactile"]
            out.append(
                {
                    "poses": np.array([s.measured_pose for s in steps]),
                    "sts": [s.images["sts"] for s in tactile],
                    "sts_reference": [s.sts_reference for s in tactile],
                }
            )
    finally:
        rig.close()
        store.close()
    return out[:count]


def _redraw_row(episodes: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The reference row: F~ of the redrawn frames against the live F~."""
    errors = [
        wrench_error(live_wrench(ep["redraw"]["sts"], ep["redraw"]["sts_reference"]), ep["live"],
                     ep["contact"])
        for ep in episodes
        if "redraw" in ep and len(ep["redraw"]["sts"]) == len(ep["sts"])
    ]  # fmt: skip
    if not errors:
        return None
    row: dict[str, Any] = {"codec": "noise-redraw (reference)", "camera": "sts", "reference": True}
    row["fz_error"] = {
        k: {a: max(e[k][a] for e in errors) for a in AXES} for k in ("mean_pct", "p95_pct")
    }
    row["within_1pct"] = all(v <= 1.0 for v in row["fz_error"]["p95_pct"].values())
    return row


def _measure_codec(codec: Codec, episodes: list[dict[str, Any]], camera: str) -> dict[str, Any]:
    sizes, enc_ms, dec_ms, psnr, errors = [], [], [], [], []
    for ep in episodes:
        frames = ep[camera]
        if not frames:
            continue
        t0 = time.perf_counter()
        blobs = codec.encode(frames)
        enc_ms.append((time.perf_counter() - t0) * 1e3 / len(frames))
        t0 = time.perf_counter()
        decoded = codec.decode(blobs)
        dec_ms.append((time.perf_counter() - t0) * 1e3 * 120 / len(frames))
        if len(decoded) != len(frames):
            raise RuntimeError(f"{codec.name}: {len(decoded)} frames back of {len(frames)}")
        sizes.append(sum(len(b) for b in blobs) / len(frames))
        exact = all(np.array_equal(a, b) for a, b in zip(frames, decoded, strict=True))
        psnr.append(
            100.0
            if exact
            else statistics.fmean(
                min(100.0, cv2.PSNR(a, b)) for a, b in zip(frames, decoded, strict=True)
            )
        )
        if camera == "sts":
            errors.append(
                wrench_error(live_wrench(decoded, ep["sts_reference"]), ep["live"], ep["contact"])
            )
    row: dict[str, Any] = {
        "codec": codec.name,
        "camera": camera,
        "kb_per_frame": round(statistics.fmean(sizes) / 1024, 2),
        "encode_ms_per_frame": round(statistics.median(enc_ms), 3),
        "decode_ms_per_120": round(statistics.median(dec_ms), 2),
        "psnr_db": round(statistics.fmean(psnr), 1),
        "lossless": all(p >= 100.0 for p in psnr),
    }
    if errors:
        row["fz_error"] = {
            k: {a: max(e[k][a] for e in errors) for a in AXES} for k in ("mean_pct", "p95_pct")
        }
        row["within_1pct"] = all(v <= 1.0 for v in row["fz_error"]["p95_pct"].values())
    return row


def measure(cfg: BenchCodecsConfig, scratch: Path) -> dict[str, Any]:
    """Record (or load) the episodes and measure every candidate on both cameras."""
    episodes = _episodes(cfg, scratch)
    if not episodes:
        raise ConfigError("no episodes with both cameras to measure")
    for ep in episodes:
        ep["live"] = live_wrench(ep["sts"], ep["sts_reference"])
    rows: list[dict[str, Any]] = []
    reference = _redraw_row(episodes)
    if reference is not None:
        rows.append(reference)
    chosen: Callable[[Codec], bool] = lambda c: not cfg.only or c.name in cfg.only  # noqa: E731
    for codec in filter(chosen, candidates()):
        for camera in ("sts", "wrist"):
            try:
                rows.append(_measure_codec(codec, episodes, camera))
            except Exception as exc:  # an encoder this FFmpeg build lacks: say so, go on
                rows.append({"codec": codec.name, "camera": camera, "error": str(exc)})
    return {
        "episodes": [ep["id"] for ep in episodes],
        "frames": {c: sum(len(ep[c]) for ep in episodes) for c in ("sts", "wrist")},
        "contact_steps": int(sum(ep["contact"].sum() for ep in episodes)),
        "rows": rows,
    }


def _table(result: dict[str, Any]) -> str:
    head = f"{'camera':<7}{'codec':<27}{'KB/fr':>7}{'enc ms':>8}{'dec/120':>9}{'PSNR':>6}  F~ err % FS mean | p95 (Fx Fy Fz tz)"
    lines = [
        f"episodes {result['episodes']}, frames {result['frames']}, contact steps "
        f"{result['contact_steps']}",
        head,
    ]
    for r in result["rows"]:
        if "error" in r:
            lines.append(f"{r['camera']:<7}{r['codec']:<27}  not measured: {r['error']}")
            continue
        err = ""
        if "fz_error" in r:
            m, p = r["fz_error"]["mean_pct"], r["fz_error"]["p95_pct"]
            err = (
                " ".join(f"{m[a]:.2f}" for a in AXES)
                + " | "
                + " ".join(f"{p[a]:.2f}" for a in AXES)
            )
        if r.get("reference"):
            lines.append(
                f"{r['camera']:<7}{r['codec']:<27}{'--':>7}{'--':>8}{'--':>9}{'--':>6}  {err}"
            )
            continue
        lines.append(
            f"{r['camera']:<7}{r['codec']:<27}{r['kb_per_frame']:>7.2f}{r['encode_ms_per_frame']:>8.2f}"
            f"{r['decode_ms_per_120']:>9.1f}{r['psnr_db']:>6.1f}  {err}"
        )
    return "\n".join(lines)


def run(cfg: BenchCodecsConfig) -> int:
    from backend.workflows.store_bench import run_in_scratch

    return run_in_scratch(cfg, "codecs", measure, _table)
