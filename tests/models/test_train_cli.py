"""``sts-studio train`` and ``sts-studio bench train`` through the real command line."""

from __future__ import annotations

import json

import pytest
from models_store_helpers import make_dataset, record_episodes

from backend import store as st
from backend.store import models
from models.synthetic import make_episodes
from studio.cli import main


@pytest.fixture
def data_dir(tmp_path):
    d = tmp_path / "data"
    with st.Store.open_in(d, wrist_format="png") as s:
        eps = make_episodes(n_episodes=2, steps=5, width=32, height=24, mode_switching=False)
        make_dataset(s, "tactile-only", record_episodes(s, eps))
    return d


def test_train_two_seeds_registers_two_models(data_dir, capsys):
    args = [
        "train",
        "tactile-only",
        "--observations",
        "sts_rgb,rel_pose",
        "--steps",
        "2",
        "--seeds",
        "0",
        "1",
        "--data",
        str(data_dir),
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "final loss" in out
    with st.Store.open_in(data_dir) as s:
        rows = models.list_models(s, dataset="tactile-only")
    assert sorted(m.seed for m in rows) == [0, 1]
    assert all(m.metrics["outputs"] == 6 and m.profile == "cpu-small" for m in rows)


@pytest.mark.parametrize(
    "extra, msg",
    [
        (["--observations", "wrist,depth"], "valid keys: wrist_rgb, sts_rgb, rel_pose"),
        (["--profile", "gpu-huge"], "valid profiles: paper, cpu-small"),
        (["--steps", "0"], "--steps must be at least 1"),
    ],
)
def test_bad_train_options_exit_2_naming_what_is_valid(data_dir, capsys, extra, msg):
    with pytest.raises(SystemExit) as info:
        main(["train", "tactile-only", "--data", str(data_dir), *extra])
    assert info.value.code == 2
    assert msg in capsys.readouterr().err


def test_unknown_dataset_exits_2_listing_known_datasets(data_dir, capsys):
    with pytest.raises(SystemExit) as info:
        main(["train", "nope", "--steps", "1", "--data", str(data_dir)])
    assert info.value.code == 2
    assert "known datasets: tactile-only" in capsys.readouterr().err


def test_bench_train_prints_one_json_object_last(capsys):
    args = [
        "bench",
        "train",
        "--profiles",
        "cpu-small",
        "--steps",
        "2",
        "--inference-calls",
        "2",
        "--json",
    ]
    assert main(args) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert "samples/s" in lines[1]
    result = json.loads(lines[-1])
    cpu_small = result["profiles"]["cpu-small"]
    assert {"samples_per_s", "loader_share", "inference_ms"} <= set(cpu_small)
    assert cpu_small["precision"] == "fp32" and cpu_small["channels_last"] is False  # CPU


def test_bench_train_refuses_a_precision_the_device_cannot_run(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "train", "--precision", "fp16"])
    assert exit_.value.code == 2
    assert "fp16 needs --device cuda" in capsys.readouterr().err


def test_reruns_never_overwrite_and_resume_continues_a_stopped_run(data_dir):
    from models.checkpoint import load_checkpoint
    from models.errors import TrainingCancelled
    from models.request import TrainRequest
    from models.run_training import train_from_store

    args = [
        "train",
        "tactile-only",
        "--observations",
        "sts_rgb",
        "--steps",
        "3",
        "--data",
        str(data_dir),
    ]
    assert main(args) == 0 and main(args) == 0
    with st.Store.open_in(data_dir) as s:
        first, second = sorted(models.list_models(s), key=lambda m: m.id)
        assert first.checkpoint_path != second.checkpoint_path
        request = TrainRequest("tactile-only", ("sts_rgb",), seed=4, steps=6)
        done = []  # progress comes after the first step: stop right there
        with pytest.raises(TrainingCancelled, match="at step 1"):
            train_from_store(
                s, data_dir, request, progress=done.append, should_stop=lambda: bool(done)
            )
    assert (
        main([*args[:-2], "--steps", "6", "--seeds", "4", "--resume", "--data", str(data_dir)]) == 0
    )
    with st.Store.open_in(data_dir) as s:
        resumed = [m for m in models.list_models(s) if m.seed == 4]
    (model,) = resumed
    ckpt = load_checkpoint(model.checkpoint_path)
    assert ckpt.step == 6 and ckpt.metadata["loss_curve"][0][0] == 1  # the stopped run's curve
