"""``python -m experiments sweep``: the command line of :func:`experiments.sweep.run_sweep`.

Usage::

    python -m experiments sweep EXPERIMENT --seeds 0 1 2 --timesteps N [--values ...] [--algos ...]
        [--env key=value ...] [--param key=value ...] [--preset paper] [--eval-episodes 10] [--eval-every N]
        [--eval-seed-start 100000]
        [--workers K] [--address ADDRESS] [--storage PATH_OR_URI] [--checkpoint-every K]
        [--max-failures 3] [--results results] [--wandb-project NAME] [--quick]
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from experiments import sweep
from experiments.cli import parse_overrides, verb_help
from experiments.commands import add_evaluation_flags
from experiments.presets import PRESET_ENV_IDS
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO, QUICK_TIMESTEPS


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments sweep",
        description=verb_help(sweep.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("experiment", choices=sorted(EXPERIMENTS))
    parser.add_argument("--seeds", type=int, nargs="+", help="training seeds (default: the experiment's)")
    parser.add_argument(
        "--timesteps", type=int, help="training slots per learner (default: the experiment's; --quick 100)"
    )
    parser.add_argument("--values", type=float, nargs="+", help="swept values (default: the experiment's)")
    parser.add_argument("--algos", nargs="+", help="algorithms (ablation: variant labels)")
    parser.add_argument("--env", nargs="*", default=[], metavar="KEY=VALUE", help="ScenarioConfig overrides")
    parser.add_argument("--param", nargs="*", default=[], metavar="KEY=VALUE", help="zoo hyperparameter overrides")
    parser.add_argument(
        "--preset",
        choices=sorted(PRESET_ENV_IDS),
        help="'paper': the paper's modelling and learner choices as written (results go to <experiment>_paper)",
    )
    add_evaluation_flags(parser)
    parser.add_argument("--eval-every", type=int, help="slots between curve evaluations (default: a tenth)")
    parser.add_argument(
        "--workers", type=int, help="local CPUs = trials at once (default: all cores; 0: in this process, no Ray)"
    )
    parser.add_argument("--address", help="Ray cluster address (default: RAY_ADDRESS, else a local Ray)")
    parser.add_argument("--storage", help="Tune storage path or URI, shared by all nodes (default runs/tune)")
    parser.add_argument("--checkpoint-every", type=int, default=0, help="slots between checkpoints (default: ~10)")
    parser.add_argument("--max-failures", type=int, default=3, help="restarts of a trial whose worker died")
    parser.add_argument("--results", type=Path, default=Path("results"), help="root of the result files")
    parser.add_argument("--name", help="results folder (default: the experiment)")
    parser.add_argument("--replace", action="store_true", help="retrain and replace result files of other trials")
    parser.add_argument(
        "--no-reuse",
        dest="reuse",
        action="store_false",
        help="train a trial that another experiment's folder holds instead of copying its file",
    )
    parser.add_argument(
        "--trust-storage",
        action="store_true",
        help="restore a Tune experiment of --storage without checking that you wrote it (docs/reliability.md)",
    )
    parser.add_argument("--wandb-project", help="also log every trial to this wandb project")
    parser.add_argument("--quick", action="store_true", help="tiny scenario and budget (tests)")
    return parser


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """The command line; exits with status 1 (after writing the summary) when any trial did not finish."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    experiment = EXPERIMENTS[args.experiment]
    name = args.name or args.experiment
    if args.preset is not None and args.preset != experiment.preset:
        experiment = replace(experiment, preset=args.preset)
        name = args.name or f"{args.experiment}_{args.preset}"
    env_kwargs = {**(QUICK_SCENARIO if args.quick else {}), **parse_overrides(args.env)}
    params = {**(QUICK_PARAMS if args.quick else {}), **parse_overrides(args.param)}
    timesteps = (
        args.timesteps if args.timesteps is not None else (QUICK_TIMESTEPS if args.quick else experiment.timesteps)
    )
    seeds = args.seeds or list(experiment.seeds)
    values = args.values or (experiment.quick_values if args.quick else None)
    try:
        specs = experiment.specs(
            seeds,
            timesteps,
            values=values,
            algos=args.algos,
            env_kwargs=env_kwargs,
            params=params,
            eval_episodes=args.eval_episodes,
            eval_every=args.eval_every,
            eval_seed_start=args.eval_seed_start,
        )
    except ValueError as error:
        raise SystemExit(str(error)) from error
    settings = {
        "argv": argv,
        "timesteps": timesteps,
        "seeds": seeds,
        "env_kwargs": env_kwargs,
        "params": params,
        "eval_episodes": args.eval_episodes,
        "eval_seed_start": args.eval_seed_start,
        "checkpoint_every": args.checkpoint_every,
    }
    summary = sweep.run_sweep(
        name,
        specs,
        results=args.results,
        storage=args.storage,
        address=args.address,
        workers=args.workers,
        checkpoint_every=args.checkpoint_every,
        max_failures=args.max_failures,
        wandb_project=args.wandb_project,
        settings=settings,
        replace=args.replace,
        reuse=args.reuse,
        trust_storage=args.trust_storage,
    )
    unfinished = [t["run_name"] for t in summary["trials"] if t["status"] != "finished"]
    if unfinished:
        raise SystemExit(f"{len(unfinished)} of {len(summary['trials'])} trials did not finish: {unfinished}")
    return summary
