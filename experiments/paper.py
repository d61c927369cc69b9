"""The paper's experiments (Sec. VI, Figs. 2-6), one reproducible command each.

=================  ===========  ==========================================================================
command            figure       what it runs and plots
=================  ===========  ==========================================================================
``convergence``    Fig. 2(c)    trains HMCD, MASAC, MADDPG, SAL (evaluates Random): training episode
                                reward against episodes, mean +- std over seeds
``lr``             Fig. 2(a)    HMCD convergence for learning rates ``--values`` (7e-4, 3e-3, 1e-4)
``gamma``          Fig. 2(b)    HMCD convergence for discount factors ``--values`` (0.90, 0.99, 0.999)
``uav_count``      Figs. 3-4    average sum rate and total UAV energy per episode against N_M
                                (4, 8, 12, 16), all five algorithms, deterministic evaluation
``ris_size``       Fig. 5       average sum rate against N_S (60 .. 100 = 6 x 10 .. 10 x 10), all five
``trajectory``     Fig. 6       3D and top view of one evaluation episode (``--model PATH``, or HMCD
                                trained briefly), and the episode's interactive viewer
                                ``trajectory.html`` (its data: ``episode_seed<seed>.npz``)
``report``         all          no training: rebuilds ``results.md`` (the Sec. VI-C claims beside the
                                measured values) and its figures from the sweep's result files into
                                ``--docs`` (default ``outputs/report``; ``make report`` writes ``docs/``)
=================  ===========  ==========================================================================

The figures draw 95 % confidence intervals over seeds (rliable's stratified bootstrap,
:mod:`experiments.stats`): bands around the mean training curves, error bars on the bars. Many seeds run
in parallel (and on a cluster) through :mod:`experiments.sweep`, whose result files ``report`` reads.

Usage: ``python -m experiments.paper FIGURE [key=value ...] [--timesteps N | --paper-budget] [--seeds 0 1]
[--eval-episodes 5] [--algos hmcd masac ...] [--values ...] [--param key=value ...] [--out outputs/paper]
[--quick]`` where each ``key=value`` overrides a :class:`star_ris_uvaa.ScenarioConfig` field (e.g.
``direct_blockage_db=10``, the regime where N_M and N_S matter as in the paper). Put the overrides right
after ``FIGURE`` or after ``--``: the list flags (``--seeds``, ``--values``, ``--algos``) take every
following word.

Hyperparameters are read from ``zoo_configs/<algo>.yml`` (:func:`experiments.zoo_config.zoo_hyperparams`),
``--param`` overrides them like rl_zoo3's ``-params``. The figures, their default budgets, seeds,
algorithms and swept values are the registry :data:`experiments.figures.FIGURES`. The budgets are
CPU-sized (docs/experiments.md): far below the paper's 300,000 slots (``--paper-budget``, the configs'
``n_timesteps``), so the figures show the start of learning, not the paper's converged policies.
Each figure writes ``<out>/<figure>/results.json`` (every plotted number, settings, seeds, budgets, wall
times) and ``<out>/<figure>/<figure>.png``.

Measured wall times of the default commands on this project's 2-core development machine (shared, load
average 0.9-2.3, 1 torch thread; docs/experiments.md): ``convergence`` 856 s (2,000 slots x 2 seeds x 4
learners), ``lr`` 718 s, ``gamma`` 660 s, ``uav_count`` 377 s, ``ris_size`` 341 s, ``trajectory`` 126 s;
each ``--quick`` command 6-10 s.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch as th

from experiments.algorithms import PAPER_ALGOS
from experiments.cli import parse_overrides, plain_text
from experiments.figures import FIGURES, run_figure
from experiments.paper_figures import Settings
from experiments.zoo_config import paper_timesteps

#: Smoke setting of ``--quick`` (tests): a tiny scenario, learning after 50 slots, 100-slot runs.
QUICK_SCENARIO: dict[str, Any] = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 10}
QUICK_PARAMS: dict[str, Any] = {"learning_starts": 50, "batch_size": 32}
QUICK_TIMESTEPS = 100
QUICK_EVAL_EPISODES = 2


def build_parser() -> argparse.ArgumentParser:
    """The command line: one subcommand per figure, the common flags on each."""
    common = argparse.ArgumentParser(add_help=False)
    budget = common.add_mutually_exclusive_group()
    budget.add_argument("--timesteps", type=int, help="training slots per run (default: the figure's CPU budget)")
    budget.add_argument("--paper-budget", action="store_true", help="the configs' n_timesteps (300,000 slots)")
    common.add_argument("--seeds", type=int, nargs="+", help="training seeds (default: the figure's)")
    common.add_argument("--eval-episodes", type=int, help="evaluation episodes per policy (default 5; quick 2)")
    common.add_argument("--algos", nargs="+", choices=PAPER_ALGOS, help="algorithms (default: the figure's)")
    common.add_argument("--values", type=float, nargs="+", help="swept values (lr, gamma, N_M, N_S)")
    common.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="hyperparameter override of the learners, repeatable (like rl_zoo3 -params)",
    )
    common.add_argument("--window", type=int, default=5, help="moving-average window of the curves (episodes)")
    common.add_argument("--out", type=Path, default=Path("outputs/paper"), help="output root")
    common.add_argument("--threads", type=int, default=1, help="torch threads (1 is fastest on 2 shared cores)")
    common.add_argument("--save-models", action="store_true", help="save the trained models under <out>/models")
    common.add_argument("--quick", action="store_true", help="tiny smoke setting (tests): 3 UAVs, 2 x 3 RIS, 100 slots")
    common.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    parser = argparse.ArgumentParser(
        prog="python -m experiments.paper",
        description=plain_text(__doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="figure", required=True, metavar="FIGURE")
    report = commands.add_parser("report", help="rebuild docs/results.md and its figures from result files")
    report.add_argument("--results", type=Path, help="root of the result files (default: results/)")
    report.add_argument(
        "--docs", type=Path, help="where results.md and figures/ go (default outputs/report; make report: docs/)"
    )
    for name, figure in FIGURES.items():
        sub = commands.add_parser(name, parents=[common], help=figure.help, description=figure.help)
        if figure.takes_model:
            sub.add_argument("--model", type=Path, help="trained model (.zip); default: train --algos[0] briefly")
            sub.add_argument("--eval-seed", type=int, help="env seed of the episode (default 100000)")
    return parser


def settings_from_args(args: argparse.Namespace, argv: Sequence[str]) -> Settings:
    """Resolve the figure's defaults, ``--quick`` and the flags into :class:`Settings`."""
    defaults = FIGURES[args.figure]
    if args.quick and args.paper_budget:
        raise SystemExit("--quick and --paper-budget exclude each other")
    env_kwargs = {**(QUICK_SCENARIO if args.quick else {}), **parse_overrides(args.overrides)}
    params = {**(QUICK_PARAMS if args.quick else {}), **parse_overrides(args.param)}
    if args.paper_budget:
        timesteps = None
    elif args.timesteps is not None:
        timesteps = args.timesteps
    else:
        timesteps = QUICK_TIMESTEPS if args.quick else defaults.timesteps
    seeds = args.seeds if args.seeds is not None else list(defaults.seeds[:1] if args.quick else defaults.seeds)
    eval_episodes = args.eval_episodes or (QUICK_EVAL_EPISODES if args.quick else 5)
    values = args.values or list(defaults.quick_values if args.quick else defaults.values)
    return Settings(
        figure=args.figure,
        out=args.out / args.figure,
        timesteps=timesteps,
        seeds=list(seeds),
        eval_episodes=eval_episodes,
        algos=list(args.algos or defaults.algos),
        values=[float(v) for v in values],
        env_kwargs=env_kwargs,
        params=params,
        window=args.window,
        quick=args.quick,
        save_models=args.save_models,
        model=getattr(args, "model", None),
        eval_seed=getattr(args, "eval_seed", None),
        threads=args.threads,
        argv=list(argv),
    )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run one figure; print its table and paths; return the report written to ``results.json``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    if args.figure == "report":
        from experiments.report import main as build_report

        return build_report(
            [
                *(["--results", str(args.results)] if args.results else []),
                *(["--docs", str(args.docs)] if args.docs else []),
            ]
        )
    settings = settings_from_args(args, argv)
    th.set_num_threads(settings.threads)
    print(f"== {settings.figure}: {FIGURES[settings.figure].help} ==")
    budgets = {algo: settings.budget(algo) for algo in settings.algos if algo != "random"}
    print(
        f"scenario {settings.env_kwargs or '(default)'}, seeds {settings.seeds}, training slots per run "
        f"{budgets or '-'} (paper: {paper_timesteps('hmcd')}), {settings.eval_episodes} evaluation "
        "episodes"
    )
    start = time.perf_counter()
    report = run_figure(settings)
    report = {
        "figure": settings.figure,
        "settings": settings.to_json(),
        **report,
        "wall_seconds": time.perf_counter() - start,
    }
    settings.out.mkdir(parents=True, exist_ok=True)
    results = settings.out / "results.json"
    results.write_text(json.dumps(report, indent=2, default=str))
    print(report.pop("table"))
    print(f"wall time {report['wall_seconds']:.0f} s\nfigure:  {report['png']}\nresults: {results}")
    return report


if __name__ == "__main__":
    main()
