"""Checkpoints: model, optimiser, step, config and RNG state in one file.

Written atomically (temporary file, then rename) so a kill never leaves half a checkpoint.
Read with ``torch.load(weights_only=True)``: a checkpoint holds only tensors and plain
values, so loading one never runs code. Every way of failing to read one is a
:class:`CheckpointError` saying which file and why.
"""

from __future__ import annotations

import os
import pickle
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from models.errors import CheckpointError
from models.profiles import TrainProfile
from models.spec import PolicySpec

FORMAT = "sts-studio-policy"
VERSION = 1


@dataclass
class Checkpoint:
    """What a checkpoint holds. ``optimizer`` and ``rng`` are None in an exported model."""

    spec: PolicySpec
    profile: TrainProfile
    model: dict[str, torch.Tensor]
    step: int
    optimizer: dict[str, Any] | None = None
    rng: dict[str, Any] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)


def save_checkpoint(path: Path, ckpt: Checkpoint) -> Path:
    """Write ``ckpt`` to ``path`` atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "spec": ckpt.spec.to_dict(),
        "profile": ckpt.profile.to_dict(),
        "model": ckpt.model,
        "step": int(ckpt.step),
        "optimizer": ckpt.optimizer,
        "rng": ckpt.rng,
        "metadata": ckpt.metadata,
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(path: Path) -> Checkpoint:
    """Read a checkpoint; CheckpointError if it is missing, corrupt or from other code."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint file at {path}")
    try:
        raw = torch.load(path, map_location="cpu", weights_only=True)
    except (
        RuntimeError,
        EOFError,
        OSError,
        ValueError,
        pickle.UnpicklingError,
        zipfile.BadZipFile,
        KeyError,
        AttributeError,
        TypeError,
    ) as exc:
        raise CheckpointError(
            f"checkpoint {path} is corrupt or not a torch checkpoint ({type(exc).__name__}: "
            f"{str(exc).splitlines()[0] if str(exc) else 'unreadable'}); retrain or pick another file"
        ) from exc
    if not isinstance(raw, dict) or raw.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not an STS Studio policy checkpoint (format {FORMAT!r})")
    version = raw.get("version")
    if not isinstance(version, int) or version > VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {version!r}; this code reads up to {VERSION}"
        )
    try:
        spec = PolicySpec.from_dict(raw["spec"])
        profile = TrainProfile.from_dict(raw["profile"])
        model = raw["model"]
        step = int(raw["step"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {path} is incomplete or inconsistent: {exc}") from exc
    if not isinstance(model, dict):
        raise CheckpointError(f"checkpoint {path} holds no model weights")
    return Checkpoint(
        spec=spec,
        profile=profile,
        model=model,
        step=step,
        optimizer=raw.get("optimizer"),
        rng=raw.get("rng"),
        metadata=dict(raw.get("metadata") or {}),
    )


def load_weights(net: torch.nn.Module, state: dict[str, torch.Tensor], path: Path) -> None:
    """Load ``state`` into ``net``; CheckpointError naming mismatched tensors otherwise."""
    own = net.state_dict()
    missing = [k for k in own if k not in state]
    unexpected = [k for k in state if k not in own]
    shapes = [k for k in own if k in state and own[k].shape != state[k].shape]
    if missing or unexpected or shapes:
        raise CheckpointError(
            f"checkpoint {path} does not fit this network: missing {missing[:3]}, "
            f"unexpected {unexpected[:3]}, other shapes {shapes[:3]}"
        )
    net.load_state_dict(state, strict=True)
