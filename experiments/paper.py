"""The paper's experiments (Sec. VI, Figs. 2-6), each run in this process and drawn from its result files.

:func:`run_figure` runs an experiment's trials with the sweep's runner in this process
(:func:`experiments.sweep.run_sweep` with ``workers=0``: :func:`experiments.trial.run_trial`, one trial after
another), so its result files land in the sweep's layout, ``<out>/<figure>/<label>/seed_<s>/result.json``
with its ``series.json.xz`` and ``<out>/<figure>/summary.json``; a trial whose file is already there is not
run again. The figure is then drawn from every result file of ``<out>/<figure>/`` by the report's code
(:func:`draw_figure`, :func:`experiments.report.figures`) as ``<out>/<figure>/<figure>.png`` (with the
report's other figures of that experiment), with the per-configuration table; Fig. 6 is one episode of a
trained model (:func:`draw_model_trajectory`). Many seeds run in parallel (and on a cluster) through
:mod:`experiments.sweep`, with the same trials and files. The command line is the ``figure`` verb
(:mod:`experiments.commands.figure`), one subcommand per experiment of
:data:`experiments.sweep_specs.EXPERIMENTS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from experiments.sweep_specs import EXPERIMENTS, TRAJECTORY
from experiments.trial import TrialSpec

#: Evaluation episodes per trial (``--quick``: :data:`QUICK_EVAL_EPISODES`).
EVAL_EPISODES = 5
QUICK_EVAL_EPISODES = 2
#: Episodes of the trailing moving average of the training curves (``--window``).
WINDOW = 5


def run_figure(
    name: str,
    specs: Sequence[TrialSpec],
    out: Path,
    *,
    settings: Mapping[str, Any] | None = None,
    replace: bool = False,
    threads: int = 1,
    save_models: bool = False,
    window: int = WINDOW,
    algo: str | None = None,
    eval_seed: int | None = None,
) -> dict[str, Any]:
    """Run experiment ``name``'s trials ``specs`` in this process into ``out``, then draw its figure from the
    result files.

    :param settings: the command's settings, written to the sweep summary.
    :param replace: retrain and replace result files of other trials (:func:`experiments.sweep.run_sweep`).
    :param threads: torch threads of each trial.
    :param save_models: keep each trained model beside its result file (always for ``trajectory``).
    :param window: moving-average window of the training curves (episodes).
    :param algo: ``trajectory``: the policy whose episode is drawn (default: the experiment's first).
    :param eval_seed: ``trajectory``: env seed of the episode (default 100000).
    :return: ``experiment``, ``results`` (its folder), ``summary`` (the sweep summary), ``figures`` (paths),
        ``table`` (printable); for ``trajectory`` the episode drawn
        (:func:`experiments.paper_trajectory.draw_trajectory`).
    """
    from experiments.sweep import run_sweep
    from experiments.sweep_results import result_path

    experiment = EXPERIMENTS[name]
    folder = out / name
    print(f"== {name} ({experiment.figure}): {len(specs)} trials in this process, result files in {folder} ==")
    trajectory = experiment.kind == TRAJECTORY
    summary = run_sweep(
        name,
        specs,
        results=out,
        workers=0,
        settings=settings,
        replace=replace,
        threads=threads,
        save_models=save_models or trajectory,
    )
    if trajectory:
        model = result_path(out, name, specs[0]).parent / "model.zip"
        return {**draw_model_trajectory(name, model, algo, {}, eval_seed, folder), "summary": summary}
    return {"experiment": name, "results": str(folder), "summary": summary, **draw_figure(name, folder, window)}


def draw_figure(name: str, folder: Path, window: int = WINDOW) -> dict[str, Any]:
    """The figures of experiment ``name`` from every result file in ``folder`` (the report's code, into ``folder``),
    and its table of configurations."""
    from experiments import claims, report, result_files

    loaded = result_files.load_experiment(folder, name)
    configs = claims.configurations(name, loaded.results)
    paths = report.figures(name, configs, folder, window)
    return {"figures": [str(path) for path in paths], "table": "\n".join(report.experiment_table(configs))}


def draw_model_trajectory(
    name: str, model: Path, algo: str | None, overrides: dict[str, Any], eval_seed: int | None, folder: Path
) -> dict[str, Any]:
    """Fig. 6 of ``model``, a policy of ``algo`` (default: experiment ``name``'s first), on the scenario of
    ``overrides`` (:func:`experiments.paper_trajectory.draw_trajectory`), with the paths it wrote.

    :raises SystemExit: for an untrained policy, or no file at ``model``.
    """
    from experiments.algorithms import UNTRAINED
    from experiments.paper_trajectory import draw_trajectory

    algo = algo or EXPERIMENTS[name].algos[0]
    if algo in UNTRAINED:
        raise SystemExit("trajectory plots a trained policy: choose a learner with --algos")
    if not model.is_file():
        raise SystemExit(f"no model at {model}: run with --replace to train it again")
    drawn = draw_trajectory(model, algo, overrides, eval_seed, folder, name)
    return {"experiment": name, **drawn, "figures": [drawn["png"], drawn["html"]]}
