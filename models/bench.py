"""``sts-studio bench train``: training throughput, loader share and inference latency.

Per profile, on a synthetic in-memory dataset of 212 x 120 images with the wrist + STS +
relative pose observation set: ``samples_per_s`` (training samples per second over the timed
steps, after one warm-up step), ``loader_share`` (fraction of step time spent assembling
batches from the cache) and ``inference_ms`` (median ``Policy.act`` time at batch 1,
including the resize from 212 x 120). The paper profile runs only a few steps on a CPU.
"""

from __future__ import annotations

import json
import logging
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from models.dataset import build_dataset
from models.observations import REL_POSE, STS_RGB, WRIST_RGB
from models.policy import Policy
from models.precision import PRECISIONS
from models.profiles import PROFILES, get_profile
from models.synthetic import make_episodes
from models.trainer import Progress, Trainer
from sim.configs import ConfigError
from sim.host import HostWatch, describe

log = logging.getLogger(__name__)
BENCH_OBSERVATIONS = (WRIST_RGB, STS_RGB, REL_POSE)


@dataclass
class BenchTrainConfig:
    profiles: tuple[str, ...] = field(
        default=("cpu-small", "paper"),
        metadata={"help": f"profiles to time: {', '.join(PROFILES)}"},
    )
    paper_steps: int = field(default=4, metadata={"help": "timed steps for the paper profile"})
    steps: int = field(default=40, metadata={"help": "timed steps for the other profiles"})
    inference_calls: int = field(default=20, metadata={"help": "timed Policy.act calls"})
    threads: int | None = field(default=None, metadata={"help": "torch threads (default: torch's)"})
    device: str = field(default="cpu", metadata={"help": "cpu, cuda or auto"})
    precision: str = field(
        default="auto",
        metadata={
            "help": "auto (bf16/fp16 and channels-last on CUDA, fp32 on the CPU), fp32, bf16, fp16"
        },
    )
    beside_studio: bool = field(
        default=False,
        metadata={
            "help": "time the first profile in job processes, quiet and beside a running "
            "studio with one browser watching (see models.bench_beside)"
        },
    )
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})

    def __post_init__(self) -> None:
        unknown = [p for p in self.profiles if p not in PROFILES]
        if unknown:
            raise ConfigError(f"unknown profiles {unknown}; valid: {', '.join(PROFILES)}")
        if self.precision not in PRECISIONS:
            raise ConfigError(f"--precision {self.precision!r}: valid: {', '.join(PRECISIONS)}")
        if self.precision == "fp16" and self.device == "cpu":
            raise ConfigError("--precision fp16 needs --device cuda; on the CPU use bf16 or fp32")
        if min(self.paper_steps, self.steps, self.inference_calls) < 1:
            raise ConfigError("--paper-steps, --steps and --inference-calls must be at least 1")


def bench_profile(
    name: str,
    steps: int,
    calls: int,
    episodes: list,
    device: str = "cpu",
    precision: str = "auto",
) -> dict[str, Any]:
    profile = get_profile(name).with_overrides(
        steps=steps + 1, pretrained=False, log_every=1, checkpoint_every=10**9
    )
    data = build_dataset(
        episodes, BENCH_OBSERVATIONS, image_size=(profile.image_width, profile.image_height)
    )
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(
            data,
            profile,
            seed=0,
            checkpoint_path=Path(tmp) / "bench.pt",
            device=device,
            precision=precision,
        )
        seen: list[Progress] = []
        trainer.run(progress=seen.append)
    # Progress reports are cumulative; difference out the warm-up step.
    first, last = seen[0], seen[-1]
    total_first = profile.batch_size / first.samples_per_s
    total_last = (last.step * profile.batch_size) / last.samples_per_s
    load_first, load_last = first.loader_share * total_first, last.loader_share * total_last
    timed = total_last - total_first
    policy = Policy(trainer.net, device=device, precision=precision)
    step = episodes[0].steps[0]
    obs = {WRIST_RGB: step.wrist_rgb, STS_RGB: step.sts_rgb, REL_POSE: np.asarray(step.pose[:7])}
    policy.act(obs)
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        policy.act(obs)
        times.append((time.perf_counter() - t0) * 1e3)
    return {
        "precision": trainer.precision.name,
        "channels_last": trainer.precision.channels_last,
        "samples_per_s": steps * profile.batch_size / timed,
        "loader_share": (load_last - load_first) / timed,
        "inference_ms": float(np.median(times)),
    }


def run(config: BenchTrainConfig) -> int:
    if config.beside_studio:
        from models.bench_beside import measure_beside, print_beside

        with HostWatch() as host:
            result = measure_beside(config.profiles[0], config.steps)
        result["machine"] = host.facts()
        print_beside(result)
        print(describe(result["machine"]))
        if config.json:
            print(json.dumps(result))
        return 0
    if config.threads:
        torch.set_num_threads(config.threads)
    episodes = make_episodes(n_episodes=4, steps=30, width=212, height=120, seed=0)
    results = {}
    with HostWatch() as host:
        for name in config.profiles:
            steps = config.paper_steps if name == "paper" else config.steps
            log.info("bench train: %s, %d timed steps", name, steps)
            results[name] = bench_profile(
                name, steps, config.inference_calls, episodes, config.device, config.precision
            )
    machine = host.facts()
    if config.device.startswith("cuda"):
        machine["gpu"] = torch.cuda.get_device_name(torch.device(config.device))
    print(
        f"training bench: wrist+sts+pose, 212x120 synthetic images, {torch.get_num_threads()} threads,"
        f" device {config.device}"
    )
    print(
        f"{'profile':<10}  {'precision':>9}  {'samples/s':>9}  {'loader share':>12}"
        f"  {'inference ms':>12}"
    )
    for name, r in results.items():
        layout = "+NHWC" if r["channels_last"] else ""
        print(
            f"{name:<10}  {r['precision'] + layout:>9}  {r['samples_per_s']:>9.1f}"
            f"  {r['loader_share']:>12.3f}  {r['inference_ms']:>12.1f}"
        )
    print(describe(machine) + (f"; GPU {machine['gpu']}" if "gpu" in machine else ""))
    if config.json:
        print(json.dumps({"profiles": results, "machine": machine}))
    return 0
