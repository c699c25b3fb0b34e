"""The behaviour-cloning loop: MSE on the action, AdamW, clipping, checkpoints, resume.

One :class:`Trainer` trains one policy on one cached :class:`~models.dataset.SampleDataset`
with one profile and seed. ``run`` calls ``progress`` after its first step, every
``log_every`` steps and at the end, checks ``should_stop`` before, and within, every step (then undoes the half-done step,
saves and raises TrainingCancelled), writes the
checkpoint every ``checkpoint_every`` steps and at the end, and resumes from an existing
checkpoint when asked. ``precision`` (:mod:`models.precision`): mixed precision and the
channels-last layout on CUDA, float32 on the CPU (the default ``auto``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from models.checkpoint import Checkpoint, load_checkpoint, load_weights, save_checkpoint
from models.dataset import SampleDataset
from models.devices import resolve_device
from models.errors import CheckpointError, TrainingCancelled
from models.network import PolicyNet, build_network
from models.optim import make_optimizer, set_lr
from models.precision import resolve_precision
from models.profiles import TrainProfile

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Progress:
    """A progress report: ``step`` steps done of ``steps``; loss of the latest batch."""

    step: int
    steps: int
    loss: float
    lr: float
    samples_per_s: float
    loader_share: float


@dataclass
class TrainResult:
    step: int
    final_loss: float
    checkpoint: Path
    loss_curve: list[tuple[int, float]] = field(default_factory=list)
    samples_per_s: float = 0.0
    loader_share: float = 0.0
    weights_source: str = "random"


def seed_everything(seed: int) -> np.random.Generator:
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


class Trainer:
    """Train a policy; see the module docstring. ``metadata`` is stored in every checkpoint."""

    def __init__(
        self,
        dataset: SampleDataset,
        profile: TrainProfile,
        seed: int,
        checkpoint_path: Path,
        weights_path: Path | None = None,
        metadata: dict[str, Any] | None = None,
        device: str = "auto",
        precision: str = "auto",
        channels_last: bool | None = None,
    ) -> None:
        self.device = resolve_device(device)
        self.precision = resolve_precision(precision, self.device, channels_last)
        self.dataset = dataset.to(self.device)
        self.profile = profile
        self.seed = seed
        self.checkpoint_path = Path(checkpoint_path)
        self.rng = seed_everything(seed)
        self.spec = profile.policy_spec(dataset.observations, dataset.has_mode, dataset.fixed_mode)
        self.net: PolicyNet = build_network(self.spec, profile.pretrained, weights_path)
        self.net.to(self.device)
        self.precision.layout(self.net)
        self.optimizer = make_optimizer(self.net, profile)
        self.scaler = self.precision.grad_scaler()
        self.step = 0
        self.metadata = {
            "seed": seed,
            "observations": list(dataset.observations),
            "episodes": [str(e) for e in dataset.episode_ids],
            "samples": len(dataset),
            "weights_source": self.net.weights_source,
            "precision": self.precision.name,
            **(metadata or {}),
        }
        self.loss_curve: list[tuple[int, float]] = []

    # -- checkpoints -------------------------------------------------------------------
    def checkpoint(self) -> Checkpoint:
        return Checkpoint(
            spec=self.spec,
            profile=self.profile,
            model={k: v.detach().cpu() for k, v in self.net.state_dict().items()},
            step=self.step,
            optimizer=self.optimizer.state_dict(),
            rng={"torch": torch.get_rng_state(), "numpy": self.rng.bit_generator.state},
            metadata={**self.metadata, "loss_curve": [list(p) for p in self.loss_curve]},
        )

    def save(self) -> Path:
        return save_checkpoint(self.checkpoint_path, self.checkpoint())

    def resume(self, path: Path | None = None) -> int:
        """Continue from a checkpoint (default: our own file); returns the step it holds."""
        path = Path(path or self.checkpoint_path)
        ckpt = load_checkpoint(path)
        if ckpt.spec != self.spec:
            raise CheckpointError(
                f"checkpoint {path} is for another policy ({ckpt.spec}), not {self.spec}"
            )
        if ckpt.optimizer is None or ckpt.rng is None:
            raise CheckpointError(f"checkpoint {path} is an exported model; it cannot be resumed")
        load_weights(self.net, ckpt.model, path)
        try:
            self.optimizer.load_state_dict(ckpt.optimizer)
            torch.set_rng_state(ckpt.rng["torch"])
            self.rng.bit_generator.state = ckpt.rng["numpy"]
        except (KeyError, ValueError, TypeError, RuntimeError) as exc:
            raise CheckpointError(
                f"checkpoint {path} has unusable optimiser/RNG state: {exc}"
            ) from exc
        self.step = ckpt.step
        self.loss_curve = [(int(s), float(v)) for s, v in ckpt.metadata.get("loss_curve", [])]
        self.metadata["weights_source"] = ckpt.metadata.get("weights_source", "random")
        self.net.weights_source = self.metadata["weights_source"]
        log.info("resumed from %s at step %d", path, self.step)
        return self.step

    # -- the loop ------------------------------------------------------------------------
    def run(
        self,
        progress: Callable[[Progress], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> TrainResult:
        p = self.profile
        n = len(self.dataset)
        self.net.train()
        loss_fn = nn.MSELoss()
        load_s = total_s = 0.0
        done = 0
        loss_value = float("nan")
        stop = should_stop or (lambda: False)
        while self.step < p.steps:
            if stop():
                self.save()
                raise TrainingCancelled(f"cancelled at step {self.step} of {p.steps}")
            t0 = time.perf_counter()
            rng_state = self.rng.bit_generator.state
            buffers = {k: b.clone() for k, b in self.net.named_buffers()}  # BN stats: small
            index = torch.from_numpy(self.rng.integers(0, n, size=p.batch_size)).to(self.device)
            obs, target = self.dataset.batch(index)
            obs = self.precision.batch(obs)
            t1 = time.perf_counter()
            lr = p.lr_at(self.step)
            set_lr(self.optimizer, lr)
            with self.precision.autocast():
                loss = loss_fn(self.net(obs).float(), target)
            if stop():  # a big step on a CPU takes seconds: also stop between its phases
                self._abandon_step(buffers, rng_state)
            self.optimizer.zero_grad(set_to_none=True)
            scaler = self.scaler
            (loss if scaler is None else scaler.scale(loss)).backward()
            if stop():
                self._abandon_step(buffers, rng_state)
            if scaler is not None:
                scaler.unscale_(self.optimizer)  # clip the true gradients
            nn.utils.clip_grad_norm_(self.net.parameters(), p.grad_clip)
            if scaler is None:
                self.optimizer.step()
            else:  # skips a step whose gradients overflowed float16, and adapts its scale
                scaler.step(self.optimizer)
                scaler.update()
            self.step += 1
            loss_value = float(loss.detach())  # also waits for the GPU: honest timings
            if not np.isfinite(loss_value):
                self.save()
                raise FloatingPointError(f"loss became {loss_value} at step {self.step}")
            t2 = time.perf_counter()
            load_s += t1 - t0
            total_s += t2 - t0
            done += 1
            if done == 1 or self.step % p.log_every == 0 or self.step == p.steps:
                self.loss_curve.append((self.step, loss_value))
                if progress is not None:
                    progress(self._report(loss_value, lr, done, load_s, total_s))
            if self.step % p.checkpoint_every == 0 and self.step < p.steps:
                self.save()
        path = self.save()
        stats = self._report(loss_value, p.lr_at(max(self.step - 1, 0)), done, load_s, total_s)
        return TrainResult(
            step=self.step,
            final_loss=loss_value,
            checkpoint=path,
            loss_curve=list(self.loss_curve),
            samples_per_s=stats.samples_per_s,
            loader_share=stats.loader_share,
            weights_source=self.net.weights_source,
        )

    def _abandon_step(self, buffers: dict[str, torch.Tensor], rng_state: Mapping[str, Any]) -> None:
        """Undo a half-done step (BN statistics, batch sampling), save, raise TrainingCancelled."""
        with torch.no_grad():
            for name, buf in self.net.named_buffers():
                buf.copy_(buffers[name])
        self.rng.bit_generator.state = rng_state
        self.optimizer.zero_grad(set_to_none=True)
        self.save()
        raise TrainingCancelled(f"cancelled at step {self.step} of {self.profile.steps}")

    def _report(self, loss: float, lr: float, done: int, load_s: float, total_s: float) -> Progress:
        return Progress(
            step=self.step,
            steps=self.profile.steps,
            loss=loss,
            lr=lr,
            samples_per_s=done * self.profile.batch_size / total_s if total_s > 0 else 0.0,
            loader_share=load_s / total_s if total_s > 0 else 0.0,
        )
