"""Training profiles: typed configs in a registry keyed by name.

``paper`` is the published recipe (released code): ImageNet ResNet-18 at full width and the
full 212 x 120 image, AdamW lr 3e-4, betas (0.9, 0.95), weight decay 0.1 on weights only,
gradient clip 1.0, batch 32, 20k steps, lr halved at 10k. It is meant for a GPU.
``cpu-small`` keeps the architecture's shape (ResNet-18 topology, keypoints, MLPs) but with a
quarter of the channels, half-size images and 2k steps, so it trains in minutes on 2 cores.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

from models.errors import ProfileError
from models.spec import PolicySpec
from sim.contract import ACTION_DELTA_DIM, ACTION_DIM, IMAGE_HEIGHT, IMAGE_WIDTH


@dataclass(frozen=True)
class TrainProfile:
    """One training recipe. Sizes in pixels; lr per step; ``steps`` gradient steps."""

    name: str
    description: str
    resnet_width: int = 64
    resnet_stages: int = 4
    image_width: int = IMAGE_WIDTH
    image_height: int = IMAGE_HEIGHT
    keypoints: int = 64
    pose_hidden: int = 128
    pose_features: int = 64
    hidden: tuple[int, ...] = (256, 256, 256)
    pretrained: bool = True
    lr: float = 3e-4
    betas: tuple[float, float] = (0.9, 0.95)
    weight_decay: float = 0.1
    grad_clip: float = 1.0
    batch_size: int = 32
    steps: int = 20_000
    lr_halve_at: int = 10_000
    checkpoint_every: int = 1_000
    log_every: int = 50

    def lr_at(self, step: int) -> float:
        """Learning rate for gradient step ``step`` (0-based): halved from ``lr_halve_at`` on."""
        return self.lr * (0.5 if step >= self.lr_halve_at else 1.0)

    def policy_spec(
        self, observations: tuple[str, ...], has_mode: bool, fixed_mode: float | None = None
    ) -> PolicySpec:
        return PolicySpec(
            observations=observations,
            n_outputs=ACTION_DIM if has_mode else ACTION_DELTA_DIM,
            image_width=self.image_width,
            image_height=self.image_height,
            resnet_width=self.resnet_width,
            resnet_stages=self.resnet_stages,
            keypoints=self.keypoints,
            pose_hidden=self.pose_hidden,
            pose_features=self.pose_features,
            hidden=self.hidden,
            fixed_mode=None if has_mode else fixed_mode,
        )

    def with_overrides(self, **changes: Any) -> TrainProfile:
        """A copy with some fields changed (e.g. ``steps`` for a quick run)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        d["betas"] = list(self.betas)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainProfile:
        d = dict(d)
        d["hidden"] = tuple(d["hidden"])
        d["betas"] = tuple(d["betas"])
        return cls(**d)


PROFILES: dict[str, TrainProfile] = {
    "paper": TrainProfile(
        name="paper",
        description="published recipe: ImageNet ResNet-18, 212x120, batch 32, 20k steps (GPU)",
    ),
    "cpu-small": TrainProfile(
        name="cpu-small",
        description="ResNet-18 at quarter width on 106x60 images, 2k steps: minutes on 2 cores",
        resnet_width=16,
        image_width=106,
        image_height=60,
        pretrained=False,
        steps=2_000,
        lr_halve_at=1_000,
        checkpoint_every=250,
        log_every=25,
    ),
}


def get_profile(name: str) -> TrainProfile:
    """The profile called ``name``; ProfileError lists the valid names otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ProfileError(
            f"unknown training profile {name!r}; valid profiles: {', '.join(PROFILES)}"
        ) from None
