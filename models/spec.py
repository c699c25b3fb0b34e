"""The architecture of one policy as a plain, serialisable record (stored in checkpoints)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from models.observations import validate_keys
from sim.contract import ACTION_DELTA_DIM, ACTION_DIM, IMAGE_HEIGHT, IMAGE_WIDTH


@dataclass(frozen=True)
class PolicySpec:
    """What the network looks like; enough to rebuild it from a checkpoint.

    observations: canonical observation keys (see models.observations).
    n_outputs: 7 (6-DoF tool delta + mode, mode in [-1, 1], > 0 tactile) or 6 (no mode
        output, for datasets without mode switching; ``fixed_mode`` is then reported).
    image_width, image_height: pixels the encoders see; images are resized to this.
    resnet_width, resnet_stages: ResNet-18 first-stage channels (64 standard) and stages kept.
    keypoints: channels of the 1x1 conv before the soft-argmax (2 features each).
    pose_hidden, pose_features: pose MLPs 7 -> hidden -> features (35 -> ... for the history).
    hidden: widths of the MLP after concatenation.
    """

    observations: tuple[str, ...]
    n_outputs: int = ACTION_DIM
    image_width: int = IMAGE_WIDTH
    image_height: int = IMAGE_HEIGHT
    resnet_width: int = 64
    resnet_stages: int = 4
    keypoints: int = 64
    pose_hidden: int = 128
    pose_features: int = 64
    hidden: tuple[int, ...] = (256, 256, 256)
    fixed_mode: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "observations", validate_keys(self.observations))
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if self.n_outputs not in (ACTION_DELTA_DIM, ACTION_DIM):
            raise ValueError(
                f"n_outputs must be 7 (delta + mode) or 6 (delta), not {self.n_outputs}"
            )

    @property
    def has_mode(self) -> bool:
        return self.n_outputs == ACTION_DIM

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["observations"] = list(self.observations)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PolicySpec:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown policy spec fields {sorted(unknown)}")
        d = dict(d)
        d["observations"] = tuple(d["observations"])
        if "hidden" in d:
            d["hidden"] = tuple(d["hidden"])
        return cls(**d)
