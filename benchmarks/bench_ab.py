"""Training slots per CPU-second of one learner from two source trees, old and new code alternating.

Each measurement is a fresh subprocess with one torch (and OpenMP/MKL) thread that imports ``sb3_hmcd`` and
``star_ris_uvaa`` from one tree, builds the learner with the shipped zoo configuration
(``zoo_configs/<algo>.yml`` of ``--config-tree``, the candidate tree by default, so both trees train with
the same hyperparameters) on ``StarRisUvaa-v0`` at the defaults, flies the configuration's
``learning_starts`` warm-up and ``--warmup`` learning slots untimed, then times ``--slots`` training slots
(env step, rollout hooks and one gradient step each). The trees alternate, the order flipping every repeat,
so that a change of the machine's load hits both alike. Printed: every run, then per tree the median
slots per CPU-second (``time.process_time``: the metric, less sensitive to other processes than wall time)
and per wall second with their ranges, and the median of the per-repeat ratios new / old.

Usage::

    python -m benchmarks.bench_ab --algo hmcd --baseline-tree /path/to/checkout-of-c600649
    python -m benchmarks.bench_ab --algo masac --baseline-tree ../old --slots 300 --repeats 5
    python -m benchmarks.bench_ab --algo hmcd --baseline-tree . --candidate-params compile_update=True
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ENV_ID = "StarRisUvaa-v0"
#: Zoo keys that are not constructor arguments of the learner.
ZOO_ONLY_KEYS = ("n_timesteps", "policy", "callback", "normalize", "n_envs", "env_wrapper", "frame_stack")
REPO = Path(__file__).resolve().parent.parent


def zoo_hyperparameters(config_file: Path) -> dict[str, Any]:
    """The learner's keyword arguments from a zoo file: ``policy_kwargs`` evaluated, zoo-only keys dropped."""
    import yaml

    with open(config_file, encoding="utf-8") as handle:
        config = dict(yaml.safe_load(handle)[ENV_ID])
    for key in ZOO_ONLY_KEYS:
        config.pop(key, None)
    if isinstance(config.get("policy_kwargs"), str):
        config["policy_kwargs"] = _literal_call(config["policy_kwargs"])
    return config


def _literal_call(text: str) -> dict[str, Any]:
    """``dict(a=1, b=[2])`` as written in the zoo files, read without ``eval``."""
    node = ast.parse(text, mode="eval").body
    if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Name) or node.func.id != "dict" or node.args:
        raise ValueError(f"policy_kwargs {text!r} is not of the form dict(key=literal, ...)")
    return {keyword.arg: ast.literal_eval(keyword.value) for keyword in node.keywords if keyword.arg}


def parse_params(items: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` items (values as Python literals, else strings)."""
    params: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"parameter {item!r} is not KEY=VALUE")
        try:
            params[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            params[key] = value
    return params


def child(algo: str, config_file: Path, slots: int, warmup: int, params: dict[str, Any], seed: int) -> dict[str, Any]:
    """One measurement in this process (the tree is whatever ``sb3_hmcd`` this interpreter imports)."""
    import gymnasium as gym
    import torch as th

    import sb3_hmcd
    import star_ris_uvaa
    from sb3_hmcd import ALGORITHMS

    th.set_num_threads(1)
    hyperparameters = {**zoo_hyperparameters(config_file), **params}
    env = gym.make(star_ris_uvaa.ENV_ID)
    model = ALGORITHMS[algo]("MlpPolicy", env, seed=seed, **hyperparameters)
    started = time.perf_counter()
    total = int(hyperparameters.get("learning_starts", 100)) + warmup
    model.learn(total)
    setup = time.perf_counter() - started
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(slots, reset_num_timesteps=False)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {
        "sb3_hmcd": str(Path(sb3_hmcd.__file__).resolve().parent.parent),
        "slots_per_cpu_s": slots / cpu,
        "slots_per_s": slots / wall,
        "warmup_s": setup,
        "threads": th.get_num_threads(),
    }


def child_environment(tree: Path) -> dict[str, str]:
    """The environment of a measurement subprocess: ``tree`` (and its ``envs``) on the path, one thread."""
    return {
        **os.environ,
        "PYTHONPATH": f"{tree}{os.pathsep}{tree / 'envs'}",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "WANDB_MODE": "offline",
    }


def run_tree(tree: Path, args: argparse.Namespace, params: dict[str, Any]) -> dict[str, Any]:
    """One measurement of ``tree`` in a fresh subprocess."""
    environment = child_environment(tree)
    command = [sys.executable, str(Path(__file__).resolve()), "--child", "--algo", args.algo]
    command += ["--slots", str(args.slots), "--warmup", str(args.warmup), "--seed", str(args.seed)]
    command += ["--config", str(args.config_tree / "zoo_configs" / f"{args.algo}.yml"), "--params", json.dumps(params)]
    completed = subprocess.run(command, capture_output=True, text=True, env=environment, cwd=tree)
    if completed.returncode:
        raise SystemExit(f"{tree}: the measurement failed:\n{completed.stderr[-3000:]}")
    result = json.loads(completed.stdout.strip().splitlines()[-1])
    if Path(result["sb3_hmcd"]) != tree.resolve():
        raise SystemExit(f"{tree}: the child imported sb3_hmcd from {result['sb3_hmcd']}")
    return result


def summary(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} [{min(values):.2f}, {max(values):.2f}]"


def main(argv: list[str] | None = None) -> None:
    # A child runs under the measured tree's PYTHONPATH, whose `experiments` package (an older checkout's)
    # need not have what this one imports: only the parent reads it.
    child_run = "--child" in (sys.argv[1:] if argv is None else argv)
    if child_run:
        description = None
    else:
        from experiments.cli import plain_text

        description = plain_text(__doc__)
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="hmcd", help="a name of sb3_hmcd.ALGORITHMS (hmcd, masac, maddpg, sal)")
    parser.add_argument("--baseline-tree", type=Path, required=False, help="checkout of the old code")
    parser.add_argument("--tree", type=Path, default=REPO, help="checkout of the new code (default: this one)")
    parser.add_argument("--config-tree", type=Path, default=None, help="tree whose zoo config both use (--tree)")
    parser.add_argument("--slots", type=int, default=300, help="timed training slots per run")
    parser.add_argument("--warmup", type=int, default=50, help="untimed learning slots after learning_starts")
    parser.add_argument("--repeats", type=int, default=4, help="runs per tree, alternating")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--baseline-params", nargs="*", default=[], help="KEY=VALUE learner overrides, old tree")
    parser.add_argument("--candidate-params", nargs="*", default=[], help="KEY=VALUE learner overrides, new tree")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--config", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--params", default="{}", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        result = child(args.algo, args.config, args.slots, args.warmup, json.loads(args.params), args.seed)
        print(json.dumps(result))
        return
    if args.baseline_tree is None:
        parser.error("--baseline-tree is required")
    if min(args.slots, args.repeats) < 1 or args.warmup < 0:
        parser.error("--slots and --repeats must be positive, --warmup non-negative")
    args.config_tree = args.config_tree or args.tree
    trees = {"old": (args.baseline_tree, parse_params(args.baseline_params))}
    trees["new"] = (args.tree, parse_params(args.candidate_params))
    print(f"{args.algo}, {args.slots} timed slots per run, 1 thread; old {trees['old']}, new {trees['new']}")
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}")
    runs: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
    for repeat in range(args.repeats):
        for name in ("old", "new") if repeat % 2 == 0 else ("new", "old"):
            result = run_tree(trees[name][0], args, trees[name][1])
            runs[name].append(result)
            print(
                f"repeat {repeat}, {name}: {result['slots_per_cpu_s']:.2f} slots/CPU-s, "
                f"{result['slots_per_s']:.2f} slots/s wall (warm-up {result['warmup_s']:.1f} s)",
                flush=True,
            )
    for name in ("old", "new"):
        cpu = [r["slots_per_cpu_s"] for r in runs[name]]
        wall = [r["slots_per_s"] for r in runs[name]]
        print(f"{name}: slots/CPU-s median {summary(cpu)}, slots/s wall median {summary(wall)}")
    ratios = [n["slots_per_cpu_s"] / o["slots_per_cpu_s"] for n, o in zip(runs["new"], runs["old"])]
    print(f"new / old slots per CPU-second: median {summary(ratios)} over {len(ratios)} paired repeats")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
