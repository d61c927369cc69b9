"""The sweep runner: every trial of an experiment as one Ray Tune trial, checkpointed, resumable.

Usage::

    python -m experiments.sweep EXPERIMENT --seeds 0 1 2 --timesteps N [--values ...] [--algos ...]
        [--env key=value ...] [--param key=value ...] [--preset paper] [--eval-episodes 10] [--eval-every N]
        [--eval-seed-start 100000]
        [--workers K] [--address ADDRESS] [--storage PATH_OR_URI] [--checkpoint-every K]
        [--max-failures 3] [--results results] [--wandb-project NAME] [--quick]

``EXPERIMENT`` is one of :data:`experiments.sweep_specs.EXPERIMENTS`. Each trial runs
:func:`experiments.trial.run_trial` (the zoo config, SB3's ``learn``, the shared evaluation seeds) on one
CPU with one torch thread, reports its progress to Tune (``tune.report``: slots, the last training
episode, each learning-curve point) and checkpoints every ``--checkpoint-every`` slots (model, replay
buffer, counters, every random generator; :mod:`experiments.trial_state`).

- **Local** (no ``--address`` and no ``RAY_ADDRESS``): Ray starts on this machine with ``--workers`` CPUs
  (default: all cores), so that many trials run at once.
- **Cluster**: ``--address auto`` (or ``ray://host:10001``, or ``RAY_ADDRESS``) joins a running Ray
  cluster; ``--storage`` must then be shared by every node (an NFS path or an ``s3://`` / ``gs://`` URI).
- **Faults**: a trial whose worker dies restarts from its last checkpoint (``--max-failures`` times);
  running the same command again after the driver died resumes the sweep (``Tuner.restore``) without
  repeating finished trials. The Tune experiment is named ``<experiment>-<hash of the trial list>``.
- **Output**: one line per trial state change and a progress bar; each finished trial's
  ``result.json`` is copied to ``<results>/<experiment>/<label>/seed_<s>/result.json``, and
  ``<results>/<experiment>/summary.json`` holds the command's settings (and those of the earlier commands
  that wrote it), code version, wall time and trial states, and the per-configuration statistics of every
  result file in the folder (:mod:`experiments.stats`). TensorBoard runs (and wandb runs with
  ``--wandb-project``) are named ``<label>_seed<s>`` under each Tune trial folder.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from experiments.cli import parse_overrides, plain_text
from experiments.evaluation import EVAL_SEED_BASE
from experiments.presets import PRESET_ENV_IDS
from experiments.sweep_checks import preflight
from experiments.sweep_progress import SweepProgress, spec_from_json
from experiments.sweep_ray import experiment_path, init_ray, resolved_storage, run_on_ray
from experiments.sweep_ray import trial_dirname as _trial_dirname
from experiments.sweep_ray import trial_name as _trial_name
from experiments.sweep_results import other_trials_error, result_path, scan_trials, write_summary
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO, QUICK_TIMESTEPS
from experiments.sweep_storage import check_owner
from experiments.sweep_trainable import trainable
from experiments.trial import TrialSpec, run_trial

#: Named here too: the Tune experiments that earlier sweeps stored pickled their callback, trainable and trial
#: namers as this module's.
__all__ = [
    "SweepProgress",
    "_trial_dirname",
    "_trial_name",
    "build_parser",
    "init_ray",
    "main",
    "run_in_process",
    "run_sweep",
    "spec_from_json",
    "trainable",
]


def fingerprint(specs: Sequence[TrialSpec]) -> str:
    """A short hash of the trial list: the same command finds its own Tune experiment again."""
    text = json.dumps([asdict(spec) for spec in specs], sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:8]


def run_sweep(
    experiment: str,
    specs: Sequence[TrialSpec],
    *,
    results: Path = Path("results"),
    storage: str | None = None,
    address: str | None = None,
    workers: int | None = None,
    checkpoint_every: int = 0,
    max_failures: int = 3,
    wandb_project: str | None = None,
    settings: Mapping[str, Any] | None = None,
    on_tuner: Callable[[Any], None] | None = None,
    replace: bool = False,
    trust_storage: bool = False,
    threads: int = 1,
    save_models: bool = False,
) -> dict[str, Any]:
    """Run ``specs`` as Tune trials (resuming this sweep's Tune experiment if it exists), or one after another in
    this process (``workers=0``); write the summary.

    :param experiment: results folder name (an :data:`EXPERIMENTS` key for :mod:`experiments.report`).
    :param specs: the trials.
    :param results: root of the result files.
    :param storage: Tune storage (path or URI; default ``runs/tune`` here).
    :param address: Ray cluster address (default ``RAY_ADDRESS``, else a local Ray instance).
    :param workers: local CPUs (trials at once); on a cluster, a cap on concurrent trials; 0: no Ray, the trials
        run in this process one after another, each in one go (no checkpoint, no Tune experiment: ``storage``,
        ``address``, ``checkpoint_every``, ``max_failures`` and ``wandb_project`` are not used), and a
        trial that raises stops the command.
    :param checkpoint_every: slots between checkpoints (0: about ten per trial).
    :param max_failures: restarts of a trial whose worker died.
    :param wandb_project: also log each trial to this wandb project.
    :param settings: the command's settings, written to the summary.
    :param replace: retrain and replace result files of other trials found at the specs' paths (otherwise
        they stop the sweep before it starts, with their paths).
    :param trust_storage: restore a Tune experiment without checking that this user wrote it
        (:func:`experiments.sweep_storage.check_owner`).
    :param threads: torch threads of each in-process trial (Ray's trials run on one).
    :param save_models: keep each in-process trial's trained model beside its result file (``model.zip``).
    :return: the summary (also written to ``<results>/<experiment>/summary.json``); a trial that did not
        finish has the status ``failed`` (Tune gave up on it) or ``missing``.
    :raises SystemExit: for anything :func:`experiments.sweep_checks.preflight` finds, before Ray starts.
    """
    start = time.perf_counter()
    results = results.resolve()
    in_process = workers == 0
    storage = None if in_process else resolved_storage(storage)
    preflight(
        specs,
        results,
        experiment,
        storage,
        checkpoint_every=checkpoint_every,
        workers=workers,
        max_failures=max_failures,
    )
    todo, others = scan_trials(results, experiment, specs)
    if others and not replace:
        raise other_trials_error(others)
    if storage is None:
        run_in_process(todo, results, experiment, threads=threads, save_models=save_models)
        return write_summary(results, experiment, specs, None, settings, [], start)
    config = {"experiment": experiment, "checkpoint_every": checkpoint_every, "wandb_project": wandb_project}
    name = f"{experiment}-{fingerprint(specs)}"
    check_owner(experiment_path(storage, name), trust_storage)  # before Ray: a planted tuner.pkl is never unpickled
    failed = run_on_ray(
        config,
        specs,
        todo,
        results,
        storage=storage,
        name=name,
        address=address,
        workers=workers,
        max_failures=max_failures,
        on_tuner=on_tuner,
    )
    return write_summary(results, experiment, specs, name, settings, failed, start)


def run_in_process(
    specs: Sequence[TrialSpec], results: Path, experiment: str, *, threads: int = 1, save_models: bool = False
) -> None:
    """Run each trial with :func:`experiments.trial.run_trial` here, one after another, its result file written
    straight to its place in the results tree (:func:`experiments.sweep_results.result_path`).

    :param threads: torch threads of each trial.
    :param save_models: also save each trained model as ``model.zip`` beside its result file.
    """
    for number, spec in enumerate(specs, 1):
        print(f"{time.strftime('%H:%M:%S')} [{number - 1}/{len(specs)}] {spec.run_name}: running", flush=True)
        folder = result_path(results, experiment, spec).parent
        result = run_trial(spec, folder, threads, save_model=save_models)
        reward = result["summary"]["episode_reward"]
        print(
            f"{time.strftime('%H:%M:%S')} [{number}/{len(specs)}] {spec.run_name}: finished, evaluation reward "
            f"{reward:.2f}",
            flush=True,
        )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments.sweep",
        description=plain_text(__doc__),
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
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument(
        "--eval-seed-start",
        type=int,
        default=EVAL_SEED_BASE,
        help="first env seed of the evaluation episodes (100000: tuning; 200000: held out)",
    )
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
    summary = run_sweep(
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
        trust_storage=args.trust_storage,
    )
    unfinished = [t["run_name"] for t in summary["trials"] if t["status"] != "finished"]
    if unfinished:
        raise SystemExit(f"{len(unfinished)} of {len(summary['trials'])} trials did not finish: {unfinished}")
    return summary


if __name__ == "__main__":
    main()
