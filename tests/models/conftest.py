"""Fixtures for the models tests: one thread, no downloads, tiny networks and datasets."""

from __future__ import annotations

import pytest
import torch

from models.profiles import TrainProfile

torch.set_num_threads(1)


@pytest.fixture(autouse=True)
def _offline(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("STS_STUDIO_OFFLINE", "1")


@pytest.fixture
def tiny_profile() -> TrainProfile:
    """A network small enough to train for hundreds of steps in a few seconds."""
    return TrainProfile(
        name="tiny",
        description="test-sized",
        resnet_width=4,
        resnet_stages=2,
        image_width=32,
        image_height=24,
        keypoints=8,
        pose_hidden=16,
        pose_features=8,
        hidden=(32, 32),
        pretrained=False,
        lr=3e-3,
        batch_size=8,
        steps=20,
        lr_halve_at=10,
        checkpoint_every=5,
        log_every=5,
    )
