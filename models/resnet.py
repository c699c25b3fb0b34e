"""ResNet-18 feature trunk (no global pooling, no fc), written from the published architecture.

Parameter names match ``torchvision.models.resnet18().state_dict()`` (``conv1``, ``bn1``,
``layer1.0.conv1``, ``layer2.0.downsample.0``, ...) so ImageNet weights load by name. Two
knobs make narrower variants for CPU training: ``width`` (channels of the first stage; 64 is
the standard network) and ``stages`` (how many of the four residual stages to keep).
Narrow variants cannot take ImageNet weights (shapes differ).
"""

from __future__ import annotations

import torch
from torch import nn

STANDARD_WIDTH = 64
BLOCKS_PER_STAGE = 2  # ResNet-18: [2, 2, 2, 2]


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with batch norm and an identity (or 1x1 projected) shortcut."""

    def __init__(self, in_channels: int, channels: int, stride: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, channels, 3, stride=stride, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(channels)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = nn.Conv2d(channels, channels, 3, stride=1, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(channels)
        self.downsample: nn.Module | None = None
        if stride != 1 or in_channels != channels:
            self.downsample = nn.Sequential(
                nn.Conv2d(in_channels, channels, 1, stride=stride, bias=False),
                nn.BatchNorm2d(channels),
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class ResNet18Trunk(nn.Module):
    """ResNet-18 up to the last kept stage: (B, 3, H, W) float -> (B, C, H/s, W/s).

    The stride s is 32 with all four stages (4 -> 16 ... ), halving per stage dropped;
    ``out_channels`` is ``width * 2**(stages - 1)`` (512 for the standard network).
    """

    def __init__(self, width: int = STANDARD_WIDTH, stages: int = 4) -> None:
        super().__init__()
        if width < 1 or not 1 <= stages <= 4:
            raise ValueError(f"ResNet-18 needs width >= 1 and 1..4 stages, got {width}, {stages}")
        self.width = width
        self.stages = stages
        self.conv1 = nn.Conv2d(3, width, 7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(width)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(kernel_size=3, stride=2, padding=1)
        in_channels = width
        for i in range(stages):
            channels = width * 2**i
            stride = 1 if i == 0 else 2
            blocks = [BasicBlock(in_channels, channels, stride)]
            blocks += [BasicBlock(channels, channels, 1) for _ in range(BLOCKS_PER_STAGE - 1)]
            self.add_module(f"layer{i + 1}", nn.Sequential(*blocks))
            in_channels = channels
        self.out_channels = in_channels
        self._init_weights()

    def _init_weights(self) -> None:
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    @property
    def is_standard(self) -> bool:
        """True for the full-width, four-stage network that ImageNet weights fit."""
        return self.width == STANDARD_WIDTH and self.stages == 4

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        for i in range(self.stages):
            x = getattr(self, f"layer{i + 1}")(x)
        return x
