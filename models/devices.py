"""Which torch device to run on: ``auto`` (CUDA when available, else CPU), ``cpu``, ``cuda``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from models.errors import ModelsError

if TYPE_CHECKING:
    import torch

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str | torch.device = "auto") -> torch.device:
    """A torch.device for ``name``; ModelsError if it is unknown or CUDA is asked for but absent."""
    import torch  # here, so that checking a device name (models.request) loads no torch

    if isinstance(name, torch.device):
        return name
    base = name.split(":")[0]
    if base not in DEVICES:
        raise ModelsError(f"unknown device {name!r}; valid: {', '.join(DEVICES)} (or cuda:N)")
    if base == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if base == "cuda" and not torch.cuda.is_available():
        raise ModelsError(f"device {name!r} asked for, but this torch build sees no CUDA GPU")
    return torch.device(name)


def configure_threads(threads: int | None = None) -> int:
    """Size torch's thread pools for a job process; return the intra-op thread count.

    threads: intra-op threads (None: ``$STS_STUDIO_JOB_THREADS`` as the job runner set it
    from the cores the studio leaves, else torch's default). Inter-op parallelism is one
    thread: our models run one graph at a time, and a second pool of ``cores`` threads
    only competes with the first (and with the studio) for the same cores. OpenCV, which
    the dataset uses to decode frames, gets the same count.
    """
    import contextlib
    import os

    import cv2
    import torch

    if threads is None:
        threads = int(os.environ.get("STS_STUDIO_JOB_THREADS", "0") or 0) or None
    if threads is not None:
        if threads < 1:
            raise ModelsError(f"threads must be >= 1, got {threads}")
        torch.set_num_threads(threads)
        cv2.setNumThreads(threads)
    # raises when already set, or once parallel work ran in this process: keep that
    with contextlib.suppress(RuntimeError):
        torch.set_num_interop_threads(1)
    return torch.get_num_threads()
