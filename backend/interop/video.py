"""Camera frames as mp4 video through PyAV: episodes concatenated in one file, and back.

Frames are (H, W, 3) uint8 RGB; H and W must be even. Codecs: ``av1`` (SVT-AV1, CRF 30,
4:2:0; LeRobot's own choice), ``h264`` (x264, CRF 23, 4:2:0), both lossy, and
``h264-lossless`` (x264 RGB, CRF 0: bit-exact frames; 20 replays took 63 MB against
the store's 81 MB of PNG and JPEG frames, but 11 x longer to write than AV1). A
keyframe every 2 frames lets a reader seek to any episode quickly. Frame ``i`` of a file
has presentation time ``i / fps`` s.

Measured on 20 force-matched twin replays: the lossy codecs keep the wrist camera at
39-40 dB PSNR but the STS frames at 30-31 dB, and F~ recomputed from decoded STS frames
is 10-14 % off the F~ from the stored frames (sum |dF~| / sum |F~| over contact steps);
choose ``h264-lossless`` when the STS frames must stay exact.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import av
import numpy as np

Codec = Literal["av1", "h264", "h264-lossless"]
#: codec -> (encoder, options, pixel format given to the encoder, pixel format stored)
CODECS: dict[str, tuple[str, dict[str, str], str, str]] = {
    "av1": ("libsvtav1", {"g": "2", "crf": "30", "preset": "10"}, "yuv420p", "yuv420p"),
    "h264": ("libx264", {"g": "2", "crf": "23", "preset": "fast"}, "yuv420p", "yuv420p"),
    "h264-lossless": ("libx264rgb", {"g": "2", "crf": "0", "preset": "fast"}, "rgb24", "gbrp"),
}
CODEC_NAMES = {"av1": "av1", "h264": "h264", "h264-lossless": "h264"}  # as a decoder names them
os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 prints its whole config to stderr otherwise


class VideoWriter:
    """Append frames to one mp4 file; ``frames`` counts them, ``nbytes`` the encoded bytes so far."""

    def __init__(self, path: Path, *, fps: int, width: int, height: int, codec: Codec) -> None:
        if width % 2 or height % 2:
            raise ValueError(
                f"video frames must have even sizes for 4:2:0 chroma, got {width}x{height}"
            )
        encoder, options, pix_fmt, _stored = CODECS[codec]
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.width, self.height = width, height
        self._container = av.open(str(path), "w", format="mp4")
        self._stream: av.VideoStream = self._container.add_stream(encoder, rate=fps)  # type: ignore[assignment]
        self._stream.width, self._stream.height, self._stream.pix_fmt = width, height, pix_fmt
        self._stream.options = dict(options, threads="1")
        self.frames = 0
        self.nbytes = 0

    def write(self, frames: np.ndarray) -> None:
        """(N, H, W, 3) uint8 RGB frames, appended in order."""
        if frames.shape[1:] != (self.height, self.width, 3) or frames.dtype != np.uint8:
            raise ValueError(
                f"frames are {frames.shape} {frames.dtype}; this video takes"
                f" ({self.height}, {self.width}, 3) uint8"
            )
        for frame in frames:
            vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
            vf.pts = self.frames
            self._mux(self._stream.encode(vf))
            self.frames += 1

    def _mux(self, packets: Sequence[av.Packet]) -> None:
        for packet in packets:
            self.nbytes += packet.size
            self._container.mux(packet)

    def close(self) -> None:
        self._mux(self._stream.encode(None))
        self._container.close()


def video_info(path: Path) -> dict[str, Any]:
    """Codec, pixel format, size, fps and frame count of an mp4's first video stream."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        frames = stream.frames or sum(1 for _ in container.demux(stream) if _.size)
        return {
            "codec": {"av01": "av1", "avc1": "h264"}.get(stream.codec_tag, stream.codec_tag),
            "pix_fmt": stream.codec_context.pix_fmt,
            "width": stream.codec_context.width,
            "height": stream.codec_context.height,
            "fps": float(stream.average_rate or stream.guessed_rate or 0),
            "frames": int(frames),
        }


def read_range(path: Path, start: int, stop: int, fps: int) -> np.ndarray:
    """(stop - start, H, W, 3) uint8: frames ``start <= i < stop`` of the file (frame i at
    ``i / fps`` s), found by seeking to the keyframe before ``start``.

    Raises ValueError when the file ends before ``stop``.
    """
    out: list[np.ndarray] = []
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_count = 1
        tb = float(stream.time_base or 1.0 / fps)
        if start > 0:
            container.seek(int(start / fps / tb), stream=stream, backward=True, any_frame=False)
        for frame in container.decode(stream):
            index = round(float(frame.pts or 0) * tb * fps)
            if index >= stop:
                break
            if index >= start:
                out.append(frame.to_ndarray(format="rgb24"))
    if len(out) != stop - start:
        raise ValueError(
            f"{path}: frames {start}..{stop - 1} were expected, {len(out)} of them were found"
        )
    return np.stack(out)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB of two uint8 arrays (inf when equal)."""
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return float("inf") if mse == 0 else 10.0 * float(np.log10(255.0**2 / mse))
