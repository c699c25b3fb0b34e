"""ImageNet weights: a local file, the torch hub cache, or random init said clearly."""

from __future__ import annotations

import logging

import pytest
import torch

from models.errors import ModelsError
from models.network import build_network
from models.observations import ALL_KEYS
from models.pretrained import load_imagenet_weights
from models.resnet import ResNet18Trunk
from models.spec import PolicySpec


@pytest.fixture
def torchvision_file(tmp_path):
    """A file shaped like torchvision's resnet18 download (trunk tensors plus fc)."""
    torch.manual_seed(5)
    state = ResNet18Trunk().state_dict()
    state["fc.weight"] = torch.zeros(1000, 512)
    state["fc.bias"] = torch.zeros(1000)
    path = tmp_path / "resnet18-f37072fd.pth"
    torch.save(state, path)
    return path, state


@pytest.fixture
def empty_hub(tmp_path, monkeypatch):
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch-home"))
    return tmp_path / "torch-home" / "hub" / "checkpoints"


def test_local_file_loads_by_torchvision_names(torchvision_file, empty_hub):
    path, state = torchvision_file
    trunk = ResNet18Trunk()
    assert load_imagenet_weights(trunk, path) == f"file:{path}"
    assert torch.equal(trunk.state_dict()["layer4.1.conv2.weight"], state["layer4.1.conv2.weight"])


def test_hub_cache_is_used_for_every_image_encoder(torchvision_file, empty_hub):
    path, state = torchvision_file
    empty_hub.mkdir(parents=True)
    path.rename(empty_hub / path.name)
    net = build_network(PolicySpec(observations=ALL_KEYS), pretrained=True)
    assert net.weights_source.startswith("hub-cache:")
    for key in ("wrist_rgb", "sts_rgb"):
        got = net.encoders[key].trunk.state_dict()["conv1.weight"]
        assert torch.equal(got, state["conv1.weight"])


def test_no_weights_anywhere_means_random_init_and_a_clear_warning(empty_hub, caplog):
    with caplog.at_level(logging.WARNING, logger="models.pretrained"):
        assert load_imagenet_weights(ResNet18Trunk()) == "random"
    assert "RANDOM initialisation" in caplog.text
    assert load_imagenet_weights(ResNet18Trunk(width=16)) == "random"  # narrow: never fits


def test_unreadable_weights_file_is_an_error(tmp_path):
    bad = tmp_path / "weights.pth"
    bad.write_bytes(b"nope")
    with pytest.raises(ModelsError, match="cannot read ImageNet weights"):
        load_imagenet_weights(ResNet18Trunk(), bad)
    torch.save({"conv1.weight": torch.zeros(64, 3, 7, 7)}, bad)
    with pytest.raises(ModelsError, match="lack"):
        load_imagenet_weights(ResNet18Trunk(), bad)
