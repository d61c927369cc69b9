"""``python -m experiments train``: the command line of :func:`experiments.main_job.run_main_job` (``make train``).

Usage: ``python -m experiments train [--timesteps 20000] [--eval-episodes 5] [--seed 0]
[--out outputs/main_job] [--track] [--preset paper] [key=value ...]`` where each ``key=value`` overrides a
:class:`star_ris_uvaa.ScenarioConfig` field (e.g. ``n_uavs=4``) and ``--preset paper`` runs the paper's
modelling and learner choices as written (``StarRisUvaaPaper-v0`` and its zoo-config section).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import main_job
from experiments.cli import parse_overrides, verb_help


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments train",
        description=verb_help(main_job.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--timesteps", type=int, default=main_job.DEFAULT_TIMESTEPS, help="training budget (slots)")
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/main_job"))
    parser.add_argument("--threads", type=int, default=1, help="torch threads (see docs/training.md)")
    parser.add_argument("--track", action="store_true", help="also track the run in wandb (offline by default)")
    parser.add_argument(
        "--preset",
        choices=sorted(main_job.PRESET_ENV_IDS),
        default="default",
        help="'paper': the paper's modelling and learner choices as written (docs/modelling.md)",
    )
    parser.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    return parser


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run the main job of the command line (:func:`experiments.main_job.run_main_job`); return its report."""
    args = build_parser().parse_args(argv)
    return main_job.run_main_job(
        args.out,
        timesteps=args.timesteps,
        eval_episodes=args.eval_episodes,
        seed=args.seed,
        threads=args.threads,
        track=args.track,
        preset=args.preset,
        overrides=parse_overrides(args.overrides),
    )
