"""``sts-studio bench sim``: how fast the twin runs and how well the scripted human teaches.

With ``--fuzz N`` it instead drives N fuzz episodes (:mod:`sim.fuzz`: random and
adversarial actions on every task) and reports crashes per thousand episodes and the
wall time; the exit status is 1 when anything crashed.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.configs import ConfigError


@dataclass
class BenchSimConfig:
    seeds: int = field(
        default=20, metadata={"help": "scripted demos per task for scripted_demo_success"}
    )
    steps: int = field(default=20000, metadata={"help": "physics steps timed for the step rates"})
    json: bool = field(default=False, metadata={"help": "print one JSON object as the last line"})
    fuzz: int = field(
        default=0, metadata={"help": "run this many fuzz episodes instead (0: the timings)"}
    )
    fuzz_steps: int = field(default=30, metadata={"help": "10 Hz steps per fuzz episode"})
    fuzz_seed: int = field(default=0, metadata={"help": "seed of the first fuzz episode"})

    def __post_init__(self) -> None:
        if self.seeds < 1 or self.steps < 100:
            raise ConfigError("--seeds must be >= 1 and --steps >= 100")
        if self.fuzz < 0 or self.fuzz_steps < 1:
            raise ConfigError("--fuzz must be >= 0 episodes and --fuzz-steps >= 1")


def _step_rates(steps: int, rounds: int = 10) -> tuple[float, float]:
    """Raw and controlled physics steps per second of the same scene and state.

    The two are timed in alternating blocks and each rate is the median over blocks, so
    that load from other processes on a shared machine hits both alike."""
    from sim.twin import Twin

    twin = Twin()
    twin.reset("GlassKnobOpen", 0)
    m, d = twin.model, twin.data
    snapshot = (d.qpos.copy(), d.qvel.copy())
    block = max(100, steps // rounds)
    raw_rates, ctl_rates = [], []
    for _ in range(rounds):
        # raw: the same scene and state, torques frozen at gravity compensation
        d.qpos[:], d.qvel[:] = snapshot
        mujoco.mj_forward(m, d)
        d.ctrl[:7] = d.qfrc_bias[:7]
        t0 = time.perf_counter()
        for _ in range(block):
            mujoco.mj_step(m, d)
        raw_rates.append(block / (time.perf_counter() - t0))
        d.qpos[:], d.qvel[:] = snapshot
        mujoco.mj_forward(m, d)
        t0 = time.perf_counter()
        for _ in range(block):
            twin.physics_step()
        ctl_rates.append(block / (time.perf_counter() - t0))
    return float(np.median(raw_rates)), float(np.median(ctl_rates))


def _realtime_factor() -> float:
    from sim.demonstrator import ScriptedDemonstrator
    from sim.twin import Twin

    twin = Twin()
    demo = ScriptedDemonstrator(twin)
    twin.render_wrist(), twin.render_sts()  # create the GL context outside the timing
    images = []

    def render(_step) -> None:
        images.append((twin.render_wrist(), twin.render_sts()))

    twin.reset("GlassKnobOpen", 1)
    # a full 120-step episode: teach, then hold until the time limit
    t0 = time.perf_counter()
    result = demo.run("GlassKnobOpen", 1, on_step=render, reset=False)
    for _ in range(120 - len(result.steps)):
        twin.step_control()
        render(None)
    wall = time.perf_counter() - t0
    return 120 * 0.1 / wall


def _demo_success(seeds: int) -> dict[str, float]:
    from sim.demonstrator import ScriptedDemonstrator
    from sim.tasks import TASKS
    from sim.twin import Twin

    twin = Twin()
    demo = ScriptedDemonstrator(twin)
    return {
        name: float(
            np.mean(
                [
                    bool(getattr(demo.run(name, seed).outcome, "success", False))
                    for seed in range(seeds)
                ]
            )
        )
        for name in TASKS
    }


def run_fuzz(config: BenchSimConfig) -> int:
    from sim.fuzz import STRATEGIES, fuzz

    def progress(r) -> None:
        if r.episodes % 50 == 0 and r.episodes < config.fuzz:
            print(
                f"fuzz: {r.episodes}/{config.fuzz} episodes, {len(r.crashes)} crashes, "
                f"{r.wall_s:.0f} s",
                flush=True,
            )

    result = fuzz(config.fuzz, config.fuzz_steps, config.fuzz_seed, progress=progress)
    out = result.to_dict()
    out["fuzz_steps"] = config.fuzz_steps
    out["strategies"] = list(STRATEGIES)
    print(f"{'fuzz_episodes':28s} {out['episodes']:>10}  ({config.fuzz_steps} steps at most each)")
    print(f"{'steps':28s} {out['steps']:>10}")
    print(f"{'crashes':28s} {out['crashes']:>10}")
    print(f"{'crashes_per_1000_episodes':28s} {out['crashes_per_1000_episodes']:>10.1f}")
    print(f"{'refused_actions':28s} {out['refused_actions']:>10}  (garbage actions, refused)")
    print(f"{'saturated_sts_frames':28s} {out['saturated_sts_frames']:>10}")
    print(f"{'wall_s':28s} {out['wall_s']:>10}")
    for crash in out["first_crashes"]:
        print(f"crash {crash['task']} seed {crash['seed']} {crash['strategy']}: {crash['error']}")
    if config.json:
        print(json.dumps(out))
    return 1 if result.crashes else 0


def run(config: BenchSimConfig) -> int:
    if config.fuzz:
        return run_fuzz(config)
    raw, controlled = _step_rates(config.steps)
    rtf = _realtime_factor()
    success = _demo_success(config.seeds)
    result = {
        "mj_step_per_s": round(raw),
        "controlled_step_per_s": round(controlled),
        "controlled_over_raw": round(controlled / raw, 3),
        "episode_realtime_factor": round(rtf, 2),
        "scripted_demo_success": success,
        "seeds": config.seeds,
    }
    print(f"{'mj_step_per_s':28s} {result['mj_step_per_s']:>10}")
    print(
        f"{'controlled_step_per_s':28s} {result['controlled_step_per_s']:>10}  ({result['controlled_over_raw']:.2f} of raw)"
    )
    print(
        f"{'episode_realtime_factor':28s} {result['episode_realtime_factor']:>10}  (120 steps, wrist + STS images at 10 Hz)"
    )
    for name, rate in success.items():
        print(f"scripted_demo_success {name:17s} {rate:>6.0%}  over {config.seeds} seeds")
    if config.json:
        print(json.dumps(result))
    return 0
