"""AdamW with weight decay on weights only (conv and linear kernels), never biases or norms."""

from __future__ import annotations

import torch
from torch import nn

from models.profiles import TrainProfile


def parameter_groups(net: nn.Module, weight_decay: float) -> list[dict]:
    """Two groups: tensors with >= 2 dims (kernels) decay; biases, norm scales, scalars do not."""
    decay: list[nn.Parameter] = []
    no_decay: list[nn.Parameter] = []
    for _name, p in net.named_parameters():
        if not p.requires_grad:
            continue
        (decay if p.ndim >= 2 else no_decay).append(p)
    return [
        {"params": decay, "weight_decay": weight_decay, "name": "decay"},
        {"params": no_decay, "weight_decay": 0.0, "name": "no_decay"},
    ]


def make_optimizer(net: nn.Module, profile: TrainProfile) -> torch.optim.AdamW:
    return torch.optim.AdamW(
        parameter_groups(net, profile.weight_decay),
        lr=profile.lr,
        betas=(profile.betas[0], profile.betas[1]),
        weight_decay=profile.weight_decay,
    )


def set_lr(optimizer: torch.optim.Optimizer, lr: float) -> None:
    for group in optimizer.param_groups:
        group["lr"] = lr
