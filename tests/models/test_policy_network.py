"""Policy network: shapes for every observation subset, key errors, torchvision names."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch

from models.errors import ObservationKeyError
from models.network import PolicyNet
from models.observations import ALL_KEYS, parse_observation_set, validate_keys
from models.policy import Policy
from models.resnet import ResNet18Trunk
from models.spec import PolicySpec

SUBSETS = [c for n in range(1, 5) for c in itertools.combinations(ALL_KEYS, n)]


def tiny_spec(keys, n_outputs=7, fixed_mode=None) -> PolicySpec:
    return PolicySpec(
        observations=keys,
        n_outputs=n_outputs,
        image_width=40,
        image_height=24,
        resnet_width=4,
        resnet_stages=2,
        keypoints=8,
        pose_hidden=16,
        pose_features=8,
        hidden=(16, 16),
        fixed_mode=fixed_mode,
    )


def batch_for(keys, b=3, h=24, w=40):
    shapes = {
        "wrist_rgb": (b, 3, h, w),
        "sts_rgb": (b, 3, h, w),
        "rel_pose": (b, 7),
        "prev_rel_poses": (b, 5, 7),
    }
    return {
        k: torch.randint(0, 255, shapes[k], dtype=torch.uint8)
        if k.endswith("rgb")
        else torch.randn(shapes[k])
        for k in keys
    }


@pytest.mark.parametrize("keys", SUBSETS, ids=["+".join(k) for k in SUBSETS])
def test_every_observation_subset_gives_7_or_6_outputs(keys):
    for n_out in (7, 6):
        net = PolicyNet(tiny_spec(keys, n_out)).eval()
        out = net(batch_for(keys))
        assert out.shape == (3, n_out)
        assert torch.isfinite(out).all()


def test_encoder_input_widths_match_the_design():
    net = PolicyNet(tiny_spec(ALL_KEYS))
    assert net.encoders["rel_pose"][0].in_features == 7
    assert net.encoders["rel_pose"][2].out_features == 8
    assert net.encoders["prev_rel_poses"][0].in_features == 35
    assert net.encoders["wrist_rgb"].out_features == 16  # 2 per keypoint
    assert net.encoders["wrist_rgb"] is not net.encoders["sts_rgb"]  # one encoder per image
    # paper sizes: 64 keypoints -> 128 features, pose 7->128->64, fused 256-256-256
    full = PolicyNet(PolicySpec(observations=ALL_KEYS, resnet_width=8))
    assert full.encoders["sts_rgb"].out_features == 128
    assert full.encoders["prev_rel_poses"][2].out_features == 64
    assert [m.out_features for m in full.fused if hasattr(m, "out_features")] == [256, 256, 256]
    assert full.fused[0].in_features == 128 + 128 + 64 + 64


def test_act_returns_seven_values_even_without_mode_output():
    obs = {
        "wrist_rgb": np.zeros((120, 212, 3), np.uint8),  # resized to what the net expects
        "rel_pose": np.array([0, 0, 0, 1, 0, 0, 0], np.float32),
        "extra_key_ignored": 1,
    }
    keys = ("wrist_rgb", "rel_pose")
    assert Policy(PolicyNet(tiny_spec(keys))).act(obs).shape == (7,)
    action = Policy(PolicyNet(tiny_spec(keys, 6, fixed_mode=1.0))).act(obs)
    assert action.shape == (7,) and action[6] == 1.0
    with pytest.raises(ObservationKeyError, match="rel_pose"):
        Policy(PolicyNet(tiny_spec(keys))).act({"wrist_rgb": obs["wrist_rgb"]})


def test_unknown_observation_key_lists_valid_keys():
    with pytest.raises(ObservationKeyError) as info:
        validate_keys(["wrist_rgb", "depth"])
    msg = str(info.value)
    assert "depth" in msg
    for key in ALL_KEYS:
        assert key in msg
    with pytest.raises(ObservationKeyError, match="at least one"):
        validate_keys([])
    with pytest.raises(ObservationKeyError, match="sts_rgb"):
        parse_observation_set("wrist,pose")
    assert parse_observation_set("sts_rgb,rel_pose") == ("sts_rgb", "rel_pose")


def test_resnet_parameter_names_match_torchvision_resnet18():
    state = ResNet18Trunk().state_dict()
    assert len(state) == 120  # torchvision's 122 minus fc.weight and fc.bias
    expected = {
        "conv1.weight": (64, 3, 7, 7),
        "bn1.running_mean": (64,),
        "layer1.0.conv1.weight": (64, 64, 3, 3),
        "layer2.0.downsample.0.weight": (128, 64, 1, 1),
        "layer3.0.downsample.1.num_batches_tracked": (),
        "layer4.1.bn2.running_var": (512,),
    }
    for name, shape in expected.items():
        assert tuple(state[name].shape) == shape, name
    assert "layer1.0.downsample.0.weight" not in state
    out = ResNet18Trunk().eval()(torch.zeros(1, 3, 120, 212))
    assert out.shape == (1, 512, 4, 7)
