"""Numeric precision and memory layout of training and inference: the GPU path.

``precision`` names how the forward pass computes:

- ``fp32``: everything in float32 (the CPU's default: the CPU gains nothing from
  autocast's casts at our sizes).
- ``bf16``: ``torch.autocast`` in bfloat16 (convolutions and matrix products in bf16;
  losses, softmax and normalisation kept in float32 by autocast's rules). bfloat16 has
  float32's range, so no loss scaling is needed. The CUDA default where the GPU has it
  (Ampere and later).
- ``fp16``: autocast in float16 with a gradient scaler (float16 overflows without it).
  The CUDA default on older GPUs; CUDA only.
- ``auto``: ``bf16`` or ``fp16`` on CUDA as above, ``fp32`` on the CPU.

The weights stay float32 (autocast casts per operation), so a checkpoint is the same
whatever the precision it was trained in. On CUDA the network and its image batches are
also channels-last (NHWC), the layout cuDNN's tensor-core convolutions run in.

Pinned host memory is not used: a training run moves the whole uint8 sample cache to
the GPU once (:meth:`models.dataset.SampleDataset.to`; 20 demos of about 70 steps with
two 212 x 120 images a step are about 0.2 GB) and gathers each batch there, so no batch
crosses the bus.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from models.errors import ModelsError

if TYPE_CHECKING:
    import torch

PRECISIONS = ("auto", "fp32", "bf16", "fp16")
M = TypeVar("M", bound="torch.nn.Module")


@dataclass(frozen=True)
class Precision:
    """A resolved precision (``fp32``, ``bf16`` or ``fp16``) on a device type."""

    name: str
    device_type: str
    channels_last: bool

    def autocast(self) -> contextlib.AbstractContextManager[Any]:
        """The context the forward pass runs in."""
        import torch

        if self.name == "fp32":
            return contextlib.nullcontext()
        dtype = torch.bfloat16 if self.name == "bf16" else torch.float16
        return torch.autocast(device_type=self.device_type, dtype=dtype)

    def grad_scaler(self) -> torch.amp.GradScaler | None:
        """A gradient scaler for ``fp16``; None otherwise."""
        import torch

        return torch.amp.GradScaler(self.device_type) if self.name == "fp16" else None

    def layout(self, net: M) -> M:
        """``net`` in this precision's memory layout (in place)."""
        import torch

        if self.channels_last:  # documented for Module.to, missing from its type stubs
            net.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        return net

    def batch(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """``obs`` with its image batches (4-D) in this precision's memory layout."""
        import torch

        if not self.channels_last:
            return obs
        return {
            k: v.contiguous(memory_format=torch.channels_last) if v.dim() == 4 else v
            for k, v in obs.items()
        }


def resolve_precision(
    name: str, device: torch.device, channels_last: bool | None = None
) -> Precision:
    """The precision ``name`` (see :data:`PRECISIONS`) on ``device``; ModelsError for an
    unknown name or fp16 off CUDA. channels_last: None for the device's default (on for
    CUDA)."""
    import torch

    if name not in PRECISIONS:
        raise ModelsError(f"unknown precision {name!r}; valid: {', '.join(PRECISIONS)}")
    cuda = device.type == "cuda"
    if name == "auto":
        name = ("bf16" if torch.cuda.is_bf16_supported() else "fp16") if cuda else "fp32"
    if name == "fp16" and not cuda:
        raise ModelsError(
            "precision 'fp16' needs a CUDA device (its gradient scaler is CUDA's); "
            f"on {device.type} use 'bf16' or 'fp32'"
        )
    return Precision(name, device.type, cuda if channels_last is None else bool(channels_last))
