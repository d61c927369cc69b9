"""The sweep runner's Ray side: the local Ray instance or a cluster, the Tune experiment (new, or restored
with the result files it finished recovered), its trials' names and the copy of their result files.

:func:`run_on_ray` is what :func:`experiments.sweep.run_sweep` calls for any ``--workers`` but 0.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from experiments.ray_reaper import start_reaper
from experiments.result_files import ResultFileError, warn
from experiments.sweep_progress import copy_result, progress_callback, spec_from_json
from experiments.sweep_storage import recover_results, sign_owner
from experiments.sweep_trainable import trainable
from experiments.trial import TrialSpec

__all__ = ["TUNE_ENV", "experiment_path", "init_ray", "resolved_storage", "run_on_ray", "trial_dirname", "trial_name"]

ROOT = Path(__file__).resolve().parent.parent

#: Tune settings (environment defaults): its own console output off (this module prints one line per trial
#: state change instead); the experiment state saved at least every 5 s, besides the snapshot that each
#: trial checkpoint forces (a snapshot can still lag one checkpoint behind: each trial keeps two); no
#: warning about those frequent snapshots.
TUNE_ENV = {
    "RAY_AIR_NEW_OUTPUT": "0",
    "TUNE_GLOBAL_CHECKPOINT_S": "5",
    "TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S": "0",
}


def init_ray(address: str | None, workers: int | None) -> bool:
    """Join the cluster at ``address`` (or ``RAY_ADDRESS``), or start Ray here with ``workers`` CPUs.

    :return: whether a local Ray instance was started (to be shut down afterwards).
    """
    import ray

    paths = [str(ROOT), str(ROOT / "envs"), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
    runtime_env = {"env_vars": {"PYTHONPATH": os.pathsep.join(dict.fromkeys(paths)), "OMP_NUM_THREADS": "1"}}
    address = address or os.environ.get("RAY_ADDRESS")
    if ray.is_initialized():
        return False
    if address:
        ray.init(address=address, runtime_env=runtime_env, logging_level=logging.WARNING)
        return False
    ray.init(
        address="local",  # a new instance here, even when a `ray start` cluster runs on this machine
        num_cpus=workers or os.cpu_count() or 1,
        include_dashboard=False,
        runtime_env=runtime_env,
        logging_level=logging.WARNING,
    )
    start_reaper(os.getpid())  # Ray's agents outlive a driver killed alone otherwise
    return True


def run_on_ray(
    config: Mapping[str, Any],
    specs: Sequence[TrialSpec],
    todo: Sequence[TrialSpec],
    results: Path,
    *,
    storage: str,
    name: str,
    address: str | None,
    workers: int | None,
    max_failures: int,
    on_tuner: Callable[[Any], None] | None,
) -> list[str]:
    """Run ``todo`` as the Tune experiment ``name`` under ``storage`` (resumed if it exists) on Ray at
    ``address`` (a local instance, started and shut down here, without one); return the run names of the
    trials Tune gave up on."""
    for variable, value in TUNE_ENV.items():
        os.environ.setdefault(variable, value)
    from ray import tune

    started = init_ray(address, workers)
    try:
        tuner = _open_tuner(
            tune.with_resources(trainable, {"cpu": 1}),
            config,
            specs,
            todo,
            results,
            storage=storage,
            name=name,
            workers=workers,
            max_failures=max_failures,
        )
        path = experiment_path(storage, name)
        return [] if tuner is None else _fit(tuner, on_tuner, results, config["experiment"], specs, path)
    finally:
        if started:
            import ray

            ray.shutdown()


def resolved_storage(storage: str | None) -> str:
    """The Tune storage: ``runs/tune`` of the project by default; a local path made absolute, a URI as given."""
    storage = storage or str((ROOT / "runs" / "tune").resolve())
    if "://" not in storage:
        storage = str(Path(storage).resolve())
    return storage


def experiment_path(storage: str, name: str) -> str:
    """Where the Tune experiment ``name`` lies under ``storage`` (a path or a URI)."""
    return f"{storage.rstrip('/')}/{name}"


def _open_tuner(
    resources: Any,
    config: Mapping[str, Any],
    specs: Sequence[TrialSpec],
    todo: Sequence[TrialSpec],
    results: Path,
    *,
    storage: str,
    name: str,
    workers: int | None,
    max_failures: int,
) -> Any:
    """The sweep's Tuner: its Tune experiment ``name`` under ``storage`` restored when there is one (the
    result files of trials it finished recovered first), else a new one over ``todo`` signed as this user's,
    else ``None`` (every trial already in ``results``)."""
    from ray import tune

    experiment, path = config["experiment"], experiment_path(storage, name)
    if tune.Tuner.can_restore(path):
        print(f"resuming the sweep {path}", flush=True)
        recover_results(path, results, experiment, specs)
        return tune.Tuner.restore(path, trainable=resources, resume_unfinished=True, resume_errored=True)
    print(
        f"{experiment}: {len(specs)} trials, {len(specs) - len(todo)} already in {results}; Tune experiment {path}",
        flush=True,
    )
    if not todo:
        return None
    tuner = _new_tuner(resources, config, todo, results, name, storage, workers, max_failures)
    sign_owner(path)
    return tuner


def _new_tuner(
    resources: Any,
    config: Mapping[str, Any],
    todo: Sequence[TrialSpec],
    results: Path,
    name: str,
    storage: str,
    workers: int | None,
    max_failures: int,
) -> Any:
    """A new Tune experiment ``name`` under ``storage``: one trial of ``resources`` per spec of ``todo``, with
    ``config`` shared by all, at most ``workers`` at once, each restarted up to ``max_failures`` times."""
    from ray import tune

    return tune.Tuner(
        resources,
        param_space={**config, "spec": tune.grid_search([asdict(spec) for spec in todo])},
        tune_config=tune.TuneConfig(
            max_concurrent_trials=workers,
            reuse_actors=True,  # a finished trial's worker runs the next: its imports and compiled kernels stay
            trial_name_creator=trial_name,
            trial_dirname_creator=trial_dirname,
        ),
        run_config=tune.RunConfig(
            name=name,
            storage_path=storage,
            verbose=0,
            failure_config=tune.FailureConfig(max_failures=max_failures),
            # two: a driver killed between Tune's deleting a trial's older checkpoint and its next experiment
            # snapshot restores the checkpoint that snapshot names, which then still exists
            checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
            callbacks=[progress_callback(results, config["experiment"], len(todo))],
        ),
    )


def _fit(
    tuner: Any,
    on_tuner: Callable[[Any], None] | None,
    results: Path,
    experiment: str,
    specs: Sequence[TrialSpec],
    path: str,
) -> list[str]:
    """Run the Tuner's trials (``on_tuner`` sees it first); copy each finished trial's result file to
    ``results``, then any that only the Tune experiment at ``path`` still holds.

    :return: the run names of the trials Tune gave up on.
    """
    if on_tuner is not None:
        on_tuner(tuner)
    failed: list[str] = []
    grid = tuner.fit()
    for index in range(len(grid)):
        outcome = grid[index]
        if outcome.checkpoint is not None:
            try:
                copy_result(outcome.checkpoint, results, experiment)
            except ResultFileError as error:  # a restored trial's file of an older format: the tree keeps its own
                warn(error.problems, "not copied")
        if outcome.error is not None and outcome.config:
            failed.append(spec_from_json(outcome.config["spec"]).run_name)
    recover_results(path, results, experiment, specs)
    return failed


def trial_name(trial: Any) -> str:
    return spec_from_json(trial.config["spec"]).run_name


def trial_dirname(trial: Any) -> str:
    return f"{trial_name(trial)}_{trial.trial_id}"
