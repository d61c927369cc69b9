"""The sweep runner: every trial of an experiment as one Ray Tune trial, checkpointed, resumable.

Its command line is the ``sweep`` verb (:mod:`experiments.commands.sweep`); ``EXPERIMENT`` is one of
:data:`experiments.sweep_specs.EXPERIMENTS`. Each trial runs :func:`experiments.trial.run_trial` (the zoo
config, SB3's ``learn``, the shared evaluation seeds) on one CPU with one torch thread, reports its
progress to Tune (``tune.report``: slots, the last training episode, each learning-curve point) and
checkpoints every ``--checkpoint-every`` slots (model, replay buffer, counters, every random generator;
:mod:`experiments.trial_state`).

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

import hashlib
import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from experiments.sweep_checks import preflight
from experiments.sweep_progress import SweepProgress, spec_from_json
from experiments.sweep_ray import experiment_path, init_ray, resolved_storage, run_on_ray
from experiments.sweep_ray import trial_dirname as _trial_dirname
from experiments.sweep_ray import trial_name as _trial_name
from experiments.sweep_results import other_trials_error, result_path, scan_trials, write_summary
from experiments.sweep_reuse import reuse_trials
from experiments.sweep_storage import check_owner
from experiments.sweep_trainable import trainable
from experiments.trial import TrialSpec, resolved_hyperparams, resolved_scenario, run_trial

#: Named here too: the Tune experiments that earlier sweeps stored pickled their callback, trainable and trial
#: namers as this module's.
__all__ = [
    "SweepProgress",
    "_trial_dirname",
    "_trial_name",
    "init_ray",
    "run_in_process",
    "run_sweep",
    "spec_from_json",
    "trainable",
]


def fingerprint(specs: Sequence[TrialSpec]) -> str:
    """A short hash of the trial list, each trial with the scenario and learner configuration it resolves to:
    the same command finds its own Tune experiment again, and after a default changed (of the scenario or of
    a zoo config) starts a new one instead of restoring the trials of the old."""
    trials = [
        {**asdict(spec), "resolved": [resolved_scenario(spec.env_kwargs), resolved_hyperparams(spec)]} for spec in specs
    ]
    return hashlib.sha1(json.dumps(trials, sort_keys=True, default=str).encode()).hexdigest()[:8]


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
    reuse: bool = True,
    trust_storage: bool = False,
    threads: int = 1,
    save_models: bool = False,
) -> dict[str, Any]:
    """Run ``specs`` as Tune trials (resuming this sweep's Tune experiment if it exists), or one after another in
    this process (``workers=0``); write the summary.

    :param experiment: results folder name (an :data:`experiments.sweep_specs.EXPERIMENTS` key for
        :mod:`experiments.report`).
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
    :param reuse: copy the file of a trial that another experiment's folder holds (under any label) instead
        of training it again (:func:`experiments.sweep_reuse.reuse_trials`).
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
    if reuse:
        todo = reuse_trials(results, experiment, todo)
    if storage is None:
        run_in_process(todo, results, experiment, threads=threads, save_models=save_models)
        return write_summary(results, experiment, specs, None, settings, [], start)
    config = {
        "experiment": experiment,
        "checkpoint_every": checkpoint_every,
        "wandb_project": wandb_project,
        "results": str(results),
    }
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
