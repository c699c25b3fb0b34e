"""The policy network: per-image ResNet-18 keypoint encoders, pose MLPs, a fused MLP head.

Input: a dict keyed by observation key (see :mod:`models.observations`) with batched tensors:
images (B, 3, H, W) uint8 RGB (or float in [0, 1]), ``rel_pose`` (B, 7), ``prev_rel_poses``
(B, 5, 7) or (B, 35). Output: (B, n_outputs) = tool-frame delta (translation m, rotation
vector rad) and, with 7 outputs, the mode score (target +1 tactile, -1 visual).
"""

from __future__ import annotations

import logging
from pathlib import Path

import torch
from torch import nn

from models.errors import ObservationKeyError
from models.keypoints import SpatialSoftArgmax
from models.observations import IMAGE_KEYS, PREV_REL_POSES, REL_POSE
from models.pretrained import RANDOM, load_imagenet_weights
from models.resnet import ResNet18Trunk
from models.spec import PolicySpec
from sim.contract import N_PREV_POSES, POSE_DIM

log = logging.getLogger(__name__)

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class ImageEncoder(nn.Module):
    """(B, 3, H, W) RGB -> (B, 2 K) keypoint coordinates in [-1, 1] (ImageNet-normalised inside)."""

    def __init__(self, width: int, stages: int, keypoints: int) -> None:
        super().__init__()
        self.trunk = ResNet18Trunk(width=width, stages=stages)
        self.keypoints = nn.Conv2d(self.trunk.out_channels, keypoints, kernel_size=1)
        self.soft_argmax = SpatialSoftArgmax()
        self.mean: torch.Tensor
        self.std: torch.Tensor
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1))
        self.out_features = 2 * keypoints

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        x = image.float() / 255.0 if image.dtype == torch.uint8 else image
        x = (x - self.mean) / self.std
        return self.soft_argmax(self.keypoints(self.trunk(x)))


def mlp(sizes: list[int], final_relu: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or final_relu:
            layers.append(nn.ReLU(inplace=True))
    return nn.Sequential(*layers)


class PolicyNet(nn.Module):
    """See the module docstring. ``weights_source`` says how the image encoders started."""

    def __init__(self, spec: PolicySpec) -> None:
        super().__init__()
        self.spec = spec
        self.encoders = nn.ModuleDict()
        features = 0
        for key in spec.observations:
            if key in IMAGE_KEYS:
                enc = ImageEncoder(spec.resnet_width, spec.resnet_stages, spec.keypoints)
                self.encoders[key] = enc
                features += enc.out_features
            else:
                n_in = POSE_DIM if key == REL_POSE else POSE_DIM * N_PREV_POSES
                self.encoders[key] = mlp([n_in, spec.pose_hidden, spec.pose_features], True)
                features += spec.pose_features
        self.fused = mlp([features, *spec.hidden], final_relu=True)
        self.head = nn.Linear(spec.hidden[-1] if spec.hidden else features, spec.n_outputs)
        self.weights_source = RANDOM

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        missing = [k for k in self.spec.observations if k not in obs]
        if missing:
            raise ObservationKeyError(
                f"observation lacks {missing}; this policy takes {list(self.spec.observations)}"
            )
        parts = []
        for key in self.spec.observations:
            x = obs[key]
            if key == PREV_REL_POSES:
                x = x.reshape(x.shape[0], POSE_DIM * N_PREV_POSES)
            parts.append(self.encoders[key](x))
        return self.head(self.fused(torch.cat(parts, dim=-1)))

    def image_encoder(self, key: str) -> ImageEncoder:
        enc = self.encoders[key]
        assert isinstance(enc, ImageEncoder), key
        return enc

    def load_pretrained(self, path: Path | None = None) -> str:
        """Put ImageNet weights in every image encoder if available; return their source."""
        image_keys = [k for k in self.spec.observations if k in IMAGE_KEYS]
        if not image_keys:
            self.weights_source = "none (no image inputs)"
            return self.weights_source
        trunks = [self.image_encoder(k).trunk for k in image_keys]
        source = load_imagenet_weights(trunks[0], path)
        for trunk in trunks[1:]:
            trunk.load_state_dict(trunks[0].state_dict())
        self.weights_source = source
        return source


def build_network(
    spec: PolicySpec, pretrained: bool, weights_path: Path | None = None
) -> PolicyNet:
    """A fresh network; with ``pretrained`` the image trunks get ImageNet weights when found."""
    net = PolicyNet(spec)
    if pretrained:
        net.load_pretrained(weights_path)
    else:
        net.weights_source = RANDOM if any(k in IMAGE_KEYS for k in spec.observations) else "none"
    return net
