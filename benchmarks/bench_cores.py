"""What K training processes at once give on this machine: the ceiling of any K-worker sweep.

A sweep with K local workers runs K trials at once, one per core. If the cores were independent, K trials
would train K times the slots of one; they share caches, memory bandwidth and often a power budget, so each
trains slower beside the others. This script measures that alone, without Ray or any sweep machinery: the
same learner measurement as :mod:`benchmarks.bench_ab` (a fresh subprocess with one torch thread, the shipped
zoo configuration on ``StarRisUvaa-v0``, its warm-up untimed, then ``--slots`` timed training slots), run
alone and then K copies started together, alternating over the repeats. Printed: every run, then the median
training slots per wall second of one process alone and of each of the K together, and their **throughput
ratio** (the K processes' slots per second in all over one alone's): no K-worker sweep of such trials can
beat it on this machine, whatever its fixed costs.

Usage::

    python -m benchmarks.bench_cores                              # HMCD, 2 processes, 3 repeats
    python -m benchmarks.bench_cores --algo masac --processes 2 4 --slots 300 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from typing import Any

from benchmarks.bench_ab import REPO, child_environment, parse_params
from benchmarks.common import load_average
from experiments.cli import plain_text

CHILD = [sys.executable, "-m", "benchmarks.bench_ab", "--child"]


def child_command(algo: str, slots: int, warmup: int, seed: int, params: dict[str, Any]) -> list[str]:
    """The command line of one :mod:`benchmarks.bench_ab` measurement of this tree."""
    command = [*CHILD, "--algo", algo, "--slots", str(slots), "--warmup", str(warmup), "--seed", str(seed)]
    return [*command, "--config", str(REPO / "zoo_configs" / f"{algo}.yml"), "--params", json.dumps(params)]


def run_together(count: int, algo: str, slots: int, warmup: int, params: dict[str, Any]) -> list[dict[str, Any]]:
    """``count`` measurements started at once (seeds 0..count-1); each one's result, in seed order."""
    environment = child_environment(REPO)
    processes = [
        subprocess.Popen(
            child_command(algo, slots, warmup, seed, params),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=environment,
            cwd=REPO,
        )
        for seed in range(count)
    ]
    results = []
    for process in processes:
        out, err = process.communicate()
        if process.returncode:
            raise SystemExit(f"a measurement failed:\n{err[-3000:]}")
        results.append(json.loads(out.strip().splitlines()[-1]))
    return results


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--algo", default="hmcd", help="learner (a zoo_configs/<algo>.yml)")
    parser.add_argument("--processes", type=int, nargs="+", default=[2], help="processes at once to compare with 1")
    parser.add_argument("--slots", type=int, default=300, help="timed training slots per process")
    parser.add_argument("--warmup", type=int, default=100, help="untimed learning slots before them")
    parser.add_argument("--repeats", type=int, default=3, help="rounds (each: 1 alone, then each count at once)")
    parser.add_argument("--params", nargs="*", default=[], help="KEY=VALUE learner overrides of the zoo config")
    args = parser.parse_args(argv)
    if min(args.processes) < 2 or min(args.slots, args.repeats) < 1 or args.warmup < 0:
        parser.error("--processes must be at least 2, --slots and --repeats positive, --warmup not negative")
    if not (REPO / "zoo_configs" / f"{args.algo}.yml").is_file():
        parser.error(f"--algo: no zoo_configs/{args.algo}.yml")
    try:
        params = parse_params(args.params)
    except ValueError as error:
        parser.error(f"--params: {error}")
    print(f"cores: {os.cpu_count()}, {args.algo}, {args.slots} slots a process; load average before: {load_average()}")
    alone: list[float] = []
    together: dict[int, list[float]] = {count: [] for count in args.processes}
    totals: dict[int, list[float]] = {count: [] for count in args.processes}
    for repeat in range(args.repeats):
        (single,) = run_together(1, args.algo, args.slots, args.warmup, params)
        alone.append(single["slots_per_s"])
        print(f"repeat {repeat}, 1 alone: {single['slots_per_s']:.1f} slots/s")
        for count in args.processes:
            results = run_together(count, args.algo, args.slots, args.warmup, params)
            rates = [result["slots_per_s"] for result in results]
            together[count].extend(rates)
            totals[count].append(sum(rates))
            print(f"repeat {repeat}, {count} at once: " + ", ".join(f"{rate:.1f}" for rate in rates) + " slots/s")
    base = statistics.median(alone)
    print(f"1 alone: median {base:.1f} slots/s (range {min(alone):.1f}-{max(alone):.1f})")
    for count in args.processes:
        each, total = statistics.median(together[count]), statistics.median(totals[count])
        print(
            f"{count} at once: median {each:.1f} slots/s each ({each / base:.0%} of one alone), "
            f"{total:.1f} in all: throughput ratio {total / base:.2f}x (per-round range "
            f"{min(totals[count]) / base:.2f}-{max(totals[count]) / base:.2f}x)"
        )
    print(f"load average after: {load_average()}")


if __name__ == "__main__":
    main()
