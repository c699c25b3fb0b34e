"""A trained policy for rollouts: ``Policy.act(obs) -> (7,)`` at batch 1.

``obs`` maps observation keys to one step's values: images (H, W, 3) uint8 RGB (any size;
resized to what the network saw in training), ``rel_pose`` (7,), ``prev_rel_poses`` (5, 7)
(see :class:`models.poses.PoseHistory`). Keys the policy does not use are ignored. The action
is the (6,) tool-frame delta (m, rad rotation vector) followed by the mode (> 0 tactile);
a policy trained without mode switching reports its dataset's fixed mode.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from models.checkpoint import load_checkpoint, load_weights
from models.devices import resolve_device
from models.episodes import decode_image, resize_image
from models.errors import ObservationKeyError
from models.network import PolicyNet
from models.observations import IMAGE_KEYS, PREV_REL_POSES
from models.precision import resolve_precision
from models.spec import PolicySpec
from sim.contract import MODE_VISUAL, N_PREV_POSES, POSE_DIM


class Policy:
    """A network in eval mode plus what is needed to feed it one step at a time."""

    def __init__(
        self,
        net: PolicyNet,
        metadata: dict[str, Any] | None = None,
        device: str = "cpu",
        precision: str = "auto",
    ) -> None:
        self.device = resolve_device(device)
        self.precision = resolve_precision(precision, self.device)
        self.net = self.precision.layout(net.to(self.device)).eval()
        self.spec: PolicySpec = net.spec
        self.metadata = dict(metadata or {})

    @classmethod
    def from_checkpoint(
        cls, path: Path | str, device: str = "cpu", precision: str = "auto"
    ) -> Policy:
        """Load a trained policy (on ``device``, in ``precision``: see
        :mod:`models.precision`); CheckpointError if the file is unusable."""
        ckpt = load_checkpoint(Path(path))
        net = PolicyNet(ckpt.spec)
        load_weights(net, ckpt.model, Path(path))
        net.weights_source = str(ckpt.metadata.get("weights_source", "random"))
        meta = {**ckpt.metadata, "step": ckpt.step, "profile": ckpt.profile.name}
        return cls(net, meta, device, precision)

    def _tensor(self, key: str, value: Any) -> torch.Tensor:
        if key in IMAGE_KEYS:
            img = resize_image(
                decode_image(value, key), self.spec.image_width, self.spec.image_height
            )
            return torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).unsqueeze(0)
        arr = np.asarray(value, dtype=np.float32)
        want = (N_PREV_POSES, POSE_DIM) if key == PREV_REL_POSES else (POSE_DIM,)
        if arr.size != int(np.prod(want)):
            raise ObservationKeyError(f"{key} must have shape {want}, got {arr.shape}")
        return torch.from_numpy(arr.reshape(1, *want))

    @torch.inference_mode()
    def act(self, obs: dict[str, Any]) -> np.ndarray:
        """(7,) float32 action for one step; ObservationKeyError if a needed key is missing."""
        missing = [k for k in self.spec.observations if k not in obs]
        if missing:
            raise ObservationKeyError(
                f"observation lacks {missing}; this policy takes {list(self.spec.observations)}"
            )
        batch = {k: self._tensor(k, obs[k]).to(self.device) for k in self.spec.observations}
        with self.precision.autocast():
            out = self.net(self.precision.batch(batch))[0].float().cpu().numpy()
        out = out.astype(np.float32)
        if not self.spec.has_mode:
            mode = self.spec.fixed_mode if self.spec.fixed_mode is not None else MODE_VISUAL
            out = np.concatenate([out, np.array([mode], dtype=np.float32)])
        return out
