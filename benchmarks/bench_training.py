"""Training throughput on ``StarRisUvaa-v0`` (env step + ATSO + rollout hooks + one gradient step per slot).

The command line times HMCD per torch thread count, each in a fresh process (torch's thread pool cannot be
resized reliably once used): a warm-up (300 slots: 200 random, then learning), then the timed slots.

The suite's ``training`` section (:func:`training_section`) times every learner of
:data:`benchmarks.bench_learner.LEARNERS` with its shipped zoo configuration (``zoo_configs/<algo>.yml``)
beside Stable-Baselines3's SAC with the same hyperparameters on the same joint sizes, in one process,
interleaved round by round; the ratio of each round is taken against SAC's rate in the same round.

Usage::

    python -m benchmarks.bench_training                    # 1 and 2 torch threads, 400 timed slots
    python -m benchmarks.bench_training --threads 1 2 1 2 --slots 600
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from experiments.cli import plain_text

#: The repository's root: the working folder of the measuring subprocesses (``python -m benchmarks...``).
ROOT = Path(__file__).resolve().parent.parent
ZOO_CONFIGS = ROOT / "zoo_configs"
#: Keys of the multi-agent learners' zoo files that SB3's SAC does not take.
MULTI_AGENT_KEYS = ("velocity_transition_fraction", "clip_target_q", "velocity_transition", "attention")


def run_one(threads: int, slots: int, warmup: int = 300) -> float:
    """Slots per second of ``HMCD.learn`` after ``warmup`` slots (two thirds of them random), in this process."""
    import gymnasium as gym
    import torch as th

    import star_ris_uvaa
    from sb3_hmcd import HMCD

    th.set_num_threads(threads)
    env = gym.make(star_ris_uvaa.ENV_ID)
    model = HMCD(
        "MlpPolicy", env, learning_starts=2 * warmup // 3, batch_size=min(256, warmup), buffer_size=10_000, seed=0
    )
    model.learn(warmup)
    start = time.perf_counter()
    model.learn(slots, reset_num_timesteps=False)
    return slots / (time.perf_counter() - start)


def shipped_model(name: str) -> Any:
    """``name`` (``"SAC"`` or a learner's class name) on the default scenario with the shipped zoo
    configuration; SAC takes HMCD's file without the multi-agent keys."""
    import gymnasium as gym
    from stable_baselines3 import SAC

    import star_ris_uvaa

    from .bench_ab import zoo_hyperparameters
    from .bench_learner import LEARNERS

    algo = "hmcd" if name == "SAC" else name.lower()
    hyperparameters = zoo_hyperparameters(ZOO_CONFIGS / f"{algo}.yml")
    if name == "SAC":
        for key in MULTI_AGENT_KEYS:
            hyperparameters.pop(key, None)
    cls = SAC if name == "SAC" else LEARNERS[name]
    return cls("MlpPolicy", gym.make(star_ris_uvaa.ENV_ID), seed=0, **hyperparameters)


def training_section(names: list[str], slots: int, rounds: int, warmup: int, threads: int) -> dict[str, Any]:
    """
    Training slots per second (wall and process CPU) of SAC and ``names`` at the shipped configurations.

    :param names: Learner class names (see :data:`benchmarks.bench_learner.LEARNERS`).
    :param slots: Timed slots per learner and round.
    :param rounds: Interleaved rounds; the median is the headline.
    :param warmup: Untimed learning slots after each configuration's ``learning_starts``.
    :param threads: ``torch.set_num_threads``.
    """
    import torch as th

    th.set_num_threads(threads)
    models, errors, hidden = {}, {}, {}
    for name in ["SAC", *names]:
        try:
            model = shipped_model(name)
            model.learn(model.learning_starts + warmup)
            models[name] = model
            hidden[name] = model.policy_kwargs.get("net_arch")
        except Exception as error:  # an unfinished algorithm must not sink the whole suite
            errors[name] = f"{type(error).__name__}: {error}"
    cpu: dict[str, list[float]] = {name: [] for name in models}
    wall: dict[str, list[float]] = {name: [] for name in models}
    order = list(models)
    for index in range(rounds):
        for name in order[index % len(order) :] + order[: index % len(order)]:
            start, start_cpu = time.perf_counter(), time.process_time()
            models[name].learn(slots, reset_num_timesteps=False)
            wall[name].append(slots / (time.perf_counter() - start))
            cpu[name].append(slots / (time.process_time() - start_cpu))
    learners: dict[str, Any] = {}
    for name in models:
        entry: dict[str, Any] = {
            "net_arch": hidden[name],
            "slots_per_s": statistics.median(wall[name]),
            "slots_per_cpu_s": statistics.median(cpu[name]),
            "repeats_slots_per_s": wall[name],
        }
        if "SAC" in models:
            entry["x_sac_rate"] = statistics.median(r / s for r, s in zip(wall[name], wall["SAC"]))
        learners[name] = entry
    return {
        "status": "ok" if "HMCD" in learners else "error",
        "slots_per_round": slots,
        "rounds": rounds,
        "torch_threads": th.get_num_threads(),
        "learners": learners,
        "errors": errors,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="torch thread counts, one run each")
    parser.add_argument("--slots", type=int, default=400, help="timed slots per run")
    parser.add_argument("--warmup", type=int, default=300, help="untimed slots per run (two thirds random)")
    parser.add_argument("--child", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(f"{run_one(args.child, args.slots, args.warmup):.2f}")
        return
    for threads in args.threads:
        command = [sys.executable, "-m", "benchmarks.bench_training", "--child", str(threads)]
        command += ["--slots", str(args.slots), "--warmup", str(args.warmup)]
        completed = subprocess.run(command, check=True, capture_output=True, text=True, cwd=ROOT)
        rate = float(completed.stdout.split()[-1])
        print(f"HMCD training, default scenario, {threads} torch thread(s): {rate:.1f} slots/s")


if __name__ == "__main__":
    main()
