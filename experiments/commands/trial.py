"""``python -m experiments trial``: the command line of :func:`experiments.trial.run_trial`.

Usage (one trial)::

    python -m experiments trial --algo hmcd --seed 0 --timesteps 6000 --out results/ab/hmcd_s0 \\
        [--param velocity_transition=False ...] [--env n_uavs=4 ...] \\
        [--checkpoint-every 2000 --checkpoint-dir runs/ab/hmcd_s0] [--tensorboard runs/tb]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import trial
from experiments.algorithms import UNTRAINED
from experiments.cli import parse_overrides, verb_help
from experiments.commands import add_evaluation_flags
from experiments.presets import PRESET_ENV_IDS, preset_hyperparams, preset_scenario


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments trial",
        description=verb_help(trial.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--algo", required=True, help=f"learner or one of {list(UNTRAINED)}")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=6000)
    add_evaluation_flags(parser)
    parser.add_argument("--eval-every", type=int, default=0, help="slots between learning-curve evaluations")
    parser.add_argument("--param", nargs="*", default=[], help="zoo hyperparameter overrides key=value")
    parser.add_argument("--env", nargs="*", default=[], help="ScenarioConfig overrides key=value")
    parser.add_argument(
        "--preset",
        choices=sorted(PRESET_ENV_IDS),
        default="default",
        help="'paper': the paper's modelling and learner choices as written (--env / --param override it)",
    )
    parser.add_argument("--label", default="")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--checkpoint-every", type=int, default=0, help="slots between checkpoints (0: none)")
    parser.add_argument("--checkpoint-dir", type=Path, help="checkpoint folder; a trial restarted on it continues")
    parser.add_argument("--tensorboard", type=Path, help="TensorBoard folder (run named after algo, value, seed)")
    parser.add_argument("--save-model", action="store_true", help="save the trained model as OUT/model.zip")
    parser.add_argument("--out", type=Path, required=True)
    return parser


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run the trial of the command line; print its summary; return its result."""
    args = build_parser().parse_args(argv)
    spec = trial.TrialSpec(
        args.algo,
        args.seed,
        args.timesteps,
        {**preset_scenario(args.preset), **parse_overrides(args.env)},
        {**preset_hyperparams(args.preset, args.algo), **parse_overrides(args.param)},
        args.eval_episodes,
        args.eval_every,
        args.label,
        args.eval_seed_start,
    )
    result = trial.run_trial(
        spec,
        args.out,
        args.threads,
        checkpoint_every=args.checkpoint_every,
        checkpoint_dir=args.checkpoint_dir,
        tensorboard_log=args.tensorboard,
        save_model=args.save_model,
    )
    summary = "  ".join(f"{key} {value:.3f}" for key, value in result["summary"].items())
    print(f"{spec.label} seed {spec.seed}: {summary}  ({result['total_seconds']:.0f} s)")
    return result
