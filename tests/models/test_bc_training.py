"""Training: overfitting, checkpoints, corrupt files, resume, weight decay groups."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from models.checkpoint import load_checkpoint
from models.dataset import build_dataset
from models.errors import CheckpointError, TrainingCancelled
from models.network import PolicyNet
from models.observations import ALL_KEYS
from models.optim import parameter_groups
from models.policy import Policy
from models.spec import PolicySpec
from models.synthetic import make_episodes
from models.trainer import Trainer


@pytest.fixture
def tiny_data(tiny_profile):
    eps = make_episodes(n_episodes=2, steps=6, width=32, height=24)
    return build_dataset(
        eps, ALL_KEYS, image_size=(tiny_profile.image_width, tiny_profile.image_height)
    )


def test_tiny_policy_overfits_a_tiny_dataset(tiny_profile, tiny_data, tmp_path):
    profile = tiny_profile.with_overrides(steps=100, lr_halve_at=60, log_every=10, weight_decay=0.0)
    seen = []
    result = Trainer(tiny_data, profile, seed=0, checkpoint_path=tmp_path / "c.pt").run(seen.append)
    first = np.mean([p.loss for p in seen[:2]])
    last = np.mean([p.loss for p in seen[-3:]])
    assert last < first / 10, (first, last)
    assert seen[-1].step == 100 and seen[0].lr == pytest.approx(3e-3)
    assert seen[-1].lr == pytest.approx(1.5e-3)  # halved
    assert result.loss_curve[-1][0] == 100


def test_checkpoint_reloads_to_identical_outputs(tiny_profile, tiny_data, tmp_path):
    trainer = Trainer(tiny_data, tiny_profile, seed=3, checkpoint_path=tmp_path / "c.pt")
    result = trainer.run()
    trainer.net.eval()
    obs, _ = tiny_data.batch(torch.arange(4))
    with torch.no_grad():
        expected = trainer.net(obs)
    policy = Policy.from_checkpoint(result.checkpoint)
    with torch.no_grad():
        assert torch.equal(policy.net(obs), expected)
    step = {
        k: (v[0].permute(1, 2, 0).numpy() if v.dtype == torch.uint8 else v[0].numpy())
        for k, v in obs.items()
    }
    with torch.no_grad():
        single = policy.net({k: v[:1] for k, v in obs.items()})[0].numpy()
    np.testing.assert_array_equal(policy.act(step), single)  # act() feeds the same batch of 1
    assert policy.metadata["seed"] == 3 and policy.metadata["weights_source"] == "random"


def test_corrupt_or_foreign_checkpoint_gives_a_clear_error(tiny_profile, tiny_data, tmp_path):
    good = Trainer(tiny_data, tiny_profile, seed=0, checkpoint_path=tmp_path / "c.pt").run()
    data = good.checkpoint.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all" * 10)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(3)}, foreign)
    for path, msg in [
        (truncated, "corrupt"),
        (garbage, "corrupt"),
        (foreign, "not an STS Studio"),
        (tmp_path / "missing.pt", "no checkpoint file"),
    ]:
        with pytest.raises(CheckpointError, match=msg) as info:
            load_checkpoint(path)
        assert str(path) in str(info.value)
    other = Trainer(tiny_data, tiny_profile.with_overrides(keypoints=4), 0, tmp_path / "o.pt")
    with pytest.raises(CheckpointError, match="another policy"):
        other.resume(good.checkpoint)


def test_resume_continues_from_the_saved_step(tiny_profile, tiny_data, tmp_path):
    straight = Trainer(tiny_data, tiny_profile, seed=1, checkpoint_path=tmp_path / "a.pt").run()

    first = Trainer(tiny_data, tiny_profile, seed=1, checkpoint_path=tmp_path / "b.pt")
    checks_at_7 = []

    def cancel_inside_step_8() -> bool:  # True at the check after step 8's forward pass
        if first.step == 7:
            checks_at_7.append(1)
        return len(checks_at_7) >= 2

    with pytest.raises(TrainingCancelled, match="at step 7"):
        first.run(should_stop=cancel_inside_step_8)
    assert load_checkpoint(tmp_path / "b.pt").step == 7

    second = Trainer(tiny_data, tiny_profile, seed=1, checkpoint_path=tmp_path / "b.pt")
    assert second.resume() == 7
    steps_seen = []
    result = second.run(lambda p: steps_seen.append(p.step))
    assert steps_seen == [8, 10, 15, 20] and result.step == 20
    a = load_checkpoint(straight.checkpoint).model
    b = load_checkpoint(result.checkpoint).model
    for key in a:
        assert torch.allclose(a[key].float(), b[key].float(), atol=1e-6), key


def test_weight_decay_applies_to_weights_only():
    net = PolicyNet(PolicySpec(observations=ALL_KEYS, resnet_width=4, resnet_stages=2, hidden=(8,)))
    decay, no_decay = parameter_groups(net, 0.1)
    assert decay["weight_decay"] == 0.1 and no_decay["weight_decay"] == 0.0
    ids_decay = {id(p) for p in decay["params"]}
    named = dict(net.named_parameters())
    for name, p in named.items():
        is_norm = ".bn" in name or "downsample.1" in name or name.endswith("temperature")
        if name.endswith("bias") or is_norm:
            assert id(p) not in ids_decay, name
        else:
            assert id(p) in ids_decay, name
    assert len(decay["params"]) + len(no_decay["params"]) == len(named)


def test_mixed_precision_and_channels_last_train_and_give_a_float32_checkpoint(
    tiny_profile, tiny_data, tmp_path
):
    """The GPU path's numerics on the CPU: bf16 autocast with channels-last convolutions
    still overfits the tiny set, and its checkpoint loads as an ordinary float32 policy
    whose outputs agree with the bf16 network's to bf16's precision."""
    profile = tiny_profile.with_overrides(steps=100, lr_halve_at=60, log_every=10, weight_decay=0.0)
    seen = []
    trainer = Trainer(
        tiny_data,
        profile,
        seed=0,
        checkpoint_path=tmp_path / "c.pt",
        device="cpu",
        precision="bf16",
        channels_last=True,
    )
    result = trainer.run(seen.append)
    first, last = np.mean([p.loss for p in seen[:2]]), np.mean([p.loss for p in seen[-3:]])
    assert last < first / 5, (first, last)
    conv = next(p for p in trainer.net.parameters() if p.dim() == 4)
    assert conv.is_contiguous(memory_format=torch.channels_last)
    policy = Policy.from_checkpoint(result.checkpoint)  # the CPU's default: float32
    assert policy.metadata["precision"] == "bf16" and policy.precision.name == "fp32"
    assert all(p.dtype == torch.float32 for p in policy.net.parameters())
    obs, _ = tiny_data.batch(torch.arange(8))
    trainer.net.eval()
    with torch.no_grad(), trainer.precision.autocast():
        mixed = trainer.net(trainer.precision.batch(obs)).float()
    with torch.no_grad():
        full = policy.net(obs)
    assert torch.allclose(mixed, full, atol=0.05, rtol=0.05)
    bf16_policy = Policy.from_checkpoint(result.checkpoint, precision="bf16")
    step = {
        k: (v[0].permute(1, 2, 0).numpy() if v.dtype == torch.uint8 else v[0].numpy())
        for k, v in obs.items()
    }
    act = bf16_policy.act(step)
    assert act.dtype == np.float32 and np.allclose(act[:6], full[0, :6].numpy(), atol=0.05)


def test_a_precision_that_cannot_run_is_refused_with_what_can():
    from models.errors import ModelsError
    from models.precision import resolve_precision
    from models.request import RequestError, TrainRequest

    with pytest.raises(ModelsError, match="unknown precision 'fp8'; valid: auto, fp32, bf16, fp16"):
        resolve_precision("fp8", torch.device("cpu"))
    with pytest.raises(ModelsError, match=r"'fp16' needs a CUDA device.*use 'bf16' or 'fp32'"):
        resolve_precision("fp16", torch.device("cpu"))
    assert resolve_precision("auto", torch.device("cpu")).name == "fp32"
    with pytest.raises(RequestError, match=r"precision.*valid precisions: auto, fp32, bf16, fp16"):
        TrainRequest(dataset="d", precision="half")
