"""Sweep throughput: the same tiny 4-trial sweep with 1 and with 2 local Ray workers, side by side.

Each run is a fresh ``python -m experiments sweep`` process (its own local Ray, its own results and storage
folders), so nothing is shared between runs; the worker counts alternate over the repeats so that a change
of the machine's load hits both. Printed per run: the whole command's wall time (Ray's start included) and
the sum of the trials' own times (``total_seconds`` of each ``result.json``); then the median wall time
per worker count and its ratio. Each run's result files must give the same rewards, or the script fails.

Usage::

    python -m benchmarks.bench_sweep                    # workers 1 and 2, 2 repeats
    python -m benchmarks.bench_sweep --workers 1 2 4 --repeats 3 --timesteps 800
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from experiments.cli import plain_text

from .common import load_average

EXPERIMENT = "convergence"


def run_once(workers: int, seeds: int, timesteps: int, checkpoint_every: int) -> tuple[float, float, dict[str, float]]:
    """Wall seconds of one sweep, the sum of its trials' seconds, and each result file's evaluation reward."""
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as folder:
        root = Path(folder)
        command = [sys.executable, "-m", "experiments", "sweep", EXPERIMENT, "--quick", "--algos", "hmcd"]
        command += ["--seeds", *map(str, range(seeds)), "--timesteps", str(timesteps)]
        command += ["--checkpoint-every", str(checkpoint_every), "--workers", str(workers)]
        command += ["--results", str(root / "results"), "--storage", str(root / "ray")]
        environment = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}
        start = time.perf_counter()
        completed = subprocess.run(command, capture_output=True, text=True, env=environment)
        wall = time.perf_counter() - start
        if completed.returncode:
            raise SystemExit(f"workers={workers}: the sweep failed:\n{completed.stderr[-2000:]}")
        rewards: dict[str, float] = {}
        trial_seconds = 0.0
        for path in sorted((root / "results" / EXPERIMENT).glob("*/seed_*/result.json")):
            result = json.loads(path.read_text(encoding="utf-8"))
            rewards[f"{path.parent.parent.name}/{path.parent.name}"] = result["summary"]["episode_reward"]
            trial_seconds += result["total_seconds"]
        if len(rewards) != seeds:
            raise SystemExit(f"workers={workers}: {len(rewards)} result files, expected {seeds}")
        return wall, trial_seconds, rewards


def main() -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="local worker counts to compare")
    parser.add_argument("--repeats", type=int, default=2, help="runs per worker count (alternating)")
    parser.add_argument("--seeds", type=int, default=4, help="trials per sweep (HMCD, seeds 0..N-1)")
    parser.add_argument("--timesteps", type=int, default=400, help="training slots per trial")
    parser.add_argument("--checkpoint-every", type=int, default=100, help="slots between checkpoints")
    args = parser.parse_args()
    if min(args.workers) < 1 or min(args.repeats, args.seeds, args.timesteps, args.checkpoint_every) < 1:
        parser.error("--workers, --repeats, --seeds, --timesteps and --checkpoint-every must be positive")
    print(f"cores: {os.cpu_count()}, load average before: {load_average()}")
    walls: dict[int, list[float]] = {workers: [] for workers in args.workers}
    reference: dict[str, float] | None = None
    for repeat in range(args.repeats):
        for workers in args.workers:
            wall, trial_seconds, rewards = run_once(workers, args.seeds, args.timesteps, args.checkpoint_every)
            if reference is None:
                reference = rewards
            elif rewards != reference:
                raise SystemExit(f"workers={workers}, repeat {repeat}: rewards {rewards} differ from {reference}")
            walls[workers].append(wall)
            print(f"repeat {repeat}, {workers} worker(s): {wall:.1f} s wall, {trial_seconds:.1f} s in trials")
    base = statistics.median(walls[args.workers[0]])
    for workers in args.workers:
        median = statistics.median(walls[workers])
        print(f"{workers} worker(s): median {median:.1f} s wall, speed-up {base / median:.2f}x over {args.workers[0]}")
    print(f"load average after: {load_average()}; every run gave the same rewards")


if __name__ == "__main__":
    main()
