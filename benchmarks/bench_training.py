"""Training throughput of HMCD on ``StarRisUvaa-v0`` (env step + ATSO + one gradient step per slot).

Each thread count runs in a fresh process (torch's thread pool cannot be resized reliably once used):
a warm-up (300 slots: 200 random, then learning), then the timed slots.

Usage::

    python benchmarks/bench_training.py                    # 1 and 2 torch threads, 400 timed slots
    python benchmarks/bench_training.py --threads 1 2 1 2 --slots 600
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="torch thread counts, one run each")
    parser.add_argument("--slots", type=int, default=400, help="timed slots per run")
    parser.add_argument("--warmup", type=int, default=300, help="untimed slots per run (two thirds random)")
    parser.add_argument("--child", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(f"{run_one(args.child, args.slots, args.warmup):.2f}")
        return
    for threads in args.threads:
        command = [sys.executable, __file__, "--child", str(threads), "--slots", str(args.slots)]
        command += ["--warmup", str(args.warmup)]
        rate = float(subprocess.run(command, check=True, capture_output=True, text=True).stdout.split()[-1])
        print(f"HMCD training, default scenario, {threads} torch thread(s): {rate:.1f} slots/s")


if __name__ == "__main__":
    main()
