"""Which torch device to run on: ``auto`` (CUDA when available, else CPU), ``cpu``, ``cuda``."""

from __future__ import annotations

import torch

from models.errors import ModelsError

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str | torch.device = "auto") -> torch.device:
    """A torch.device for ``name``; ModelsError if it is unknown or CUDA is asked for but absent."""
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
