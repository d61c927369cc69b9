"""``python -m experiments figure``: the command line of :mod:`experiments.paper`, one subcommand per experiment.

=================  ===========  ==========================================================================
command            figure       what it runs and plots
=================  ===========  ==========================================================================
``convergence``    Fig. 2(c)    trains HMCD, MASAC, MADDPG, SAL (evaluates Random and the scripted
                                references): training episode reward against episodes, 95 % CI over seeds
``lr``             Fig. 2(a)    HMCD convergence for learning rates ``--values`` (7e-4, 3e-3, 1e-4)
``gamma``          Fig. 2(b)    HMCD convergence for discount factors ``--values`` (0.90, 0.99, 0.999)
``uav_count``      Figs. 3-4    average sum rate and total UAV energy per episode against N_M
                                (4, 8, 12, 16), every policy, deterministic evaluation
``ris_size``       Fig. 5       average sum rate against N_S (60 .. 100 = 6 x 10 .. 10 x 10), every policy
``trajectory``     Fig. 6       3D and top view of one evaluation episode (``--model PATH``, or HMCD
                                trained briefly), and the episode's interactive viewer
                                ``trajectory.html`` (its data: ``episode_seed<seed>.npz``)
``report``         all          no training: rebuilds ``results.md`` (the Sec. VI-C claims beside the
                                measured values) and its figures from the result files into
                                ``--docs`` (default ``outputs/report``; ``make report`` writes ``docs/``)
=================  ===========  ==========================================================================

Every other experiment of :data:`experiments.sweep_specs.EXPERIMENTS` (``ablation``, ``uav_count_blocked``,
...) is a subcommand too.

Usage: ``python -m experiments figure FIGURE [key=value ...] [--timesteps N | --paper-budget] [--seeds 0 1]
[--eval-episodes 5] [--algos hmcd masac ...] [--values ...] [--param key=value ...] [--out outputs/paper]
[--quick]`` where each ``key=value`` overrides a :class:`star_ris_uvaa.ScenarioConfig` field (e.g.
``direct_blockage_db=10``, the regime where N_M and N_S matter as in the paper). Put the overrides right
after ``FIGURE`` or after ``--``: the list flags (``--seeds``, ``--values``, ``--algos``) take every
following word.

Hyperparameters are read from ``zoo_configs/<algo>.yml`` (:func:`experiments.zoo_config.zoo_hyperparams`),
``--param`` overrides them like rl_zoo3's ``-params``. The default budgets, seeds, policies and swept values
are the experiment's in the registry. The budgets are CPU-sized (docs/experiments.md): far below the
paper's 300,000 slots (``--paper-budget``, the configs' ``n_timesteps``), so the figures show the start of
learning, not the paper's converged policies.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import paper
from experiments.cli import parse_overrides, verb_help
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO, QUICK_TIMESTEPS, TRAJECTORY
from experiments.trial import TrialSpec


def build_parser() -> argparse.ArgumentParser:
    """The command line: one subcommand per experiment of the registry, the common flags on each."""
    common = argparse.ArgumentParser(add_help=False)
    budget = common.add_mutually_exclusive_group()
    budget.add_argument("--timesteps", type=int, help="training slots per run (default: the experiment's CPU budget)")
    budget.add_argument("--paper-budget", action="store_true", help="the configs' n_timesteps (300,000 slots)")
    common.add_argument("--seeds", type=int, nargs="+", help="training seeds (default: the experiment's)")
    common.add_argument("--eval-episodes", type=int, help="evaluation episodes per policy (default 5; quick 2)")
    common.add_argument("--algos", nargs="+", help="policies or variant labels (default: the experiment's)")
    common.add_argument("--values", type=float, nargs="+", help="swept values (lr, gamma, N_M, N_S)")
    common.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="hyperparameter override of the learners, repeatable (like rl_zoo3 -params)",
    )
    common.add_argument(
        "--window", type=int, default=paper.WINDOW, help="moving-average window of the curves (episodes)"
    )
    common.add_argument("--out", type=Path, default=Path("outputs/paper"), help="root of the result files and figures")
    common.add_argument("--threads", type=int, default=1, help="torch threads (1 is fastest on 2 shared cores)")
    common.add_argument("--save-models", action="store_true", help="save each trained model beside its result file")
    common.add_argument("--replace", action="store_true", help="retrain and replace result files of other trials")
    common.add_argument("--quick", action="store_true", help="the tests' tiny scenario: 2 UAVs, 2 x 3 RIS, 100 slots")
    common.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    parser = argparse.ArgumentParser(
        prog="python -m experiments figure",
        description=verb_help(paper.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="figure", required=True, metavar="FIGURE")
    report = commands.add_parser("report", help="rebuild docs/results.md and its figures from result files")
    report.add_argument("--results", type=Path, help="root of the result files (default: results/)")
    report.add_argument(
        "--docs", type=Path, help="where results.md and figures/ go (default outputs/report; make report: docs/)"
    )
    for name, experiment in EXPERIMENTS.items():
        text = f"{experiment.figure}: {experiment.summary or name}"
        sub = commands.add_parser(name, parents=[common], help=text, description=text)
        if experiment.kind == TRAJECTORY:
            sub.add_argument("--model", type=Path, help="trained model (.zip); default: train --algos[0] briefly")
            sub.add_argument("--eval-seed", type=int, help="env seed of the episode (default 100000)")
    return parser


def trial_specs(args: argparse.Namespace) -> list[TrialSpec]:
    """The experiment's trials under the command's flags: its defaults, ``--quick``'s, then the flags.

    :raises SystemExit: for ``--quick`` with ``--paper-budget``, or values or policies the experiment refuses.
    """
    experiment = EXPERIMENTS[args.figure]
    if args.quick and args.paper_budget:
        raise SystemExit("--quick and --paper-budget exclude each other")
    if args.paper_budget:
        timesteps = None
    elif args.timesteps is not None:
        timesteps = args.timesteps
    else:
        timesteps = QUICK_TIMESTEPS if args.quick else experiment.timesteps
    try:
        return experiment.specs(
            args.seeds or list(experiment.seeds[:1] if args.quick else experiment.seeds),
            timesteps,
            values=args.values or (experiment.quick_values if args.quick else None),
            algos=args.algos,
            env_kwargs={**(QUICK_SCENARIO if args.quick else {}), **parse_overrides(args.overrides)},
            params={**(QUICK_PARAMS if args.quick else {}), **parse_overrides(args.param)},
            eval_episodes=args.eval_episodes or (paper.QUICK_EVAL_EPISODES if args.quick else paper.EVAL_EPISODES),
        )
    except ValueError as error:
        raise SystemExit(str(error)) from error


def run(args: argparse.Namespace, argv: Sequence[str]) -> dict[str, Any]:
    """Run the figure of the command line (:func:`experiments.paper.run_figure`), or with ``--model`` draw that
    model's trajectory (:func:`experiments.paper.draw_model_trajectory`); return what was written."""
    name = args.figure
    trajectory = EXPERIMENTS[name].kind == TRAJECTORY
    algo = args.algos[0] if args.algos else None
    eval_seed = args.eval_seed if trajectory else None
    if trajectory and args.model is not None:
        overrides = parse_overrides(args.overrides)
        return paper.draw_model_trajectory(name, args.model, algo, overrides, eval_seed, args.out / name)
    return paper.run_figure(
        name,
        trial_specs(args),
        args.out,
        settings={"command": "python -m experiments figure", "argv": list(argv), "out": str(args.out)},
        replace=args.replace,
        threads=args.threads,
        save_models=args.save_models,
        window=args.window,
        algo=algo,
        eval_seed=eval_seed,
    )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run one figure (or the report); print its table and paths; return what it wrote."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.figure == "report":
        from experiments.commands.report import main as build_report

        return build_report(
            [
                *(["--results", str(args.results)] if args.results else []),
                *(["--docs", str(args.docs)] if args.docs else []),
            ]
        )
    written = run(args, argv)
    print(written["table"])
    print("figures: " + ", ".join(written["figures"]))
    return written
