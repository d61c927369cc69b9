"""The paper's experiments (Sec. VI, Figs. 2-6), one reproducible command each, run in this process.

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
...) is a subcommand too. Each runs the experiment's trials with the sweep's runner in this process
(:func:`experiments.sweep.run_sweep` with ``workers=0``: :func:`experiments.trial.run_trial`, one trial after
another), so its result files land in the sweep's layout, ``<out>/<figure>/<label>/seed_<s>/result.json``
with its ``series.json.xz`` and ``<out>/<figure>/summary.json``; a trial whose file is already there is not
run again. The figure is then drawn from every result file of ``<out>/<figure>/`` by the report's code
(:func:`experiments.report.figures`) as ``<out>/<figure>/<figure>.png`` (with the report's other figures of
that experiment), and the per-configuration table is printed. Many seeds run in parallel (and on a cluster)
through :mod:`experiments.sweep`, with the same trials and files.

Usage: ``python -m experiments.paper FIGURE [key=value ...] [--timesteps N | --paper-budget] [--seeds 0 1]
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

from experiments.cli import parse_overrides, plain_text
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO, QUICK_TIMESTEPS, TRAJECTORY
from experiments.trial import TrialSpec

#: Evaluation episodes per trial (``--quick``: :data:`QUICK_EVAL_EPISODES`).
EVAL_EPISODES = 5
QUICK_EVAL_EPISODES = 2
#: Episodes of the trailing moving average of the training curves (``--window``).
WINDOW = 5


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
    common.add_argument("--window", type=int, default=WINDOW, help="moving-average window of the curves (episodes)")
    common.add_argument("--out", type=Path, default=Path("outputs/paper"), help="root of the result files and figures")
    common.add_argument("--threads", type=int, default=1, help="torch threads (1 is fastest on 2 shared cores)")
    common.add_argument("--save-models", action="store_true", help="save each trained model beside its result file")
    common.add_argument("--replace", action="store_true", help="retrain and replace result files of other trials")
    common.add_argument("--quick", action="store_true", help="the tests' tiny scenario: 2 UAVs, 2 x 3 RIS, 100 slots")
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
            eval_episodes=args.eval_episodes or (QUICK_EVAL_EPISODES if args.quick else EVAL_EPISODES),
        )
    except ValueError as error:
        raise SystemExit(str(error)) from error


def run_figure(args: argparse.Namespace, argv: Sequence[str]) -> dict[str, Any]:
    """Run the experiment's trials in this process into ``<out>``, then draw its figure from the result files.

    :return: ``experiment``, ``results`` (its folder), ``summary`` (the sweep summary), ``figures`` (paths),
        ``table`` (printable); for ``trajectory`` the episode drawn
        (:func:`experiments.paper_trajectory.draw_trajectory`).
    """
    from experiments.sweep import run_sweep
    from experiments.sweep_results import result_path

    name = args.figure
    experiment = EXPERIMENTS[name]
    folder = args.out / name
    if experiment.kind == TRAJECTORY and args.model is not None:
        return _trajectory(args, args.model, parse_overrides(args.overrides), folder)
    specs = trial_specs(args)
    print(f"== {name} ({experiment.figure}): {len(specs)} trials in this process, result files in {folder} ==")
    settings = {"command": "python -m experiments.paper", "argv": list(argv), "out": str(args.out)}
    trajectory = experiment.kind == TRAJECTORY
    summary = run_sweep(
        name,
        specs,
        results=args.out,
        workers=0,
        settings=settings,
        replace=args.replace,
        threads=args.threads,
        save_models=args.save_models or trajectory,
    )
    if trajectory:
        model = result_path(args.out, name, specs[0]).parent / "model.zip"
        return {**_trajectory(args, model, {}, folder), "summary": summary}
    return {"experiment": name, "results": str(folder), "summary": summary, **draw_figure(name, folder, args.window)}


def draw_figure(name: str, folder: Path, window: int = WINDOW) -> dict[str, Any]:
    """The figures of experiment ``name`` from every result file in ``folder`` (the report's code, into ``folder``),
    and its table of configurations."""
    from experiments import claims, report, result_files

    loaded = result_files.load_experiment(folder, name)
    configs = claims.configurations(name, loaded.results)
    paths = report.figures(name, configs, folder, window)
    return {"figures": [str(path) for path in paths], "table": "\n".join(report.experiment_table(configs))}


def _trajectory(args: argparse.Namespace, model: Path, overrides: dict[str, Any], folder: Path) -> dict[str, Any]:
    """Fig. 6 of ``model`` (:func:`experiments.paper_trajectory.draw_trajectory`), with the paths it wrote."""
    from experiments.algorithms import UNTRAINED
    from experiments.paper_trajectory import draw_trajectory

    algo = (args.algos or EXPERIMENTS[args.figure].algos)[0]
    if algo in UNTRAINED:
        raise SystemExit("trajectory plots a trained policy: choose a learner with --algos")
    if not model.is_file():
        raise SystemExit(f"no model at {model}: run with --replace to train it again")
    drawn = draw_trajectory(model, algo, overrides, args.eval_seed, folder, args.figure)
    return {"experiment": args.figure, **drawn, "figures": [drawn["png"], drawn["html"]]}


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run one figure (or the report); print its table and paths; return what it wrote."""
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
    written = run_figure(args, argv)
    print(written["table"])
    print("figures: " + ", ".join(written["figures"]))
    return written


if __name__ == "__main__":
    main()
