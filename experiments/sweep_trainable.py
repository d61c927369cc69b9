"""The sweep's Tune trainable: one trial of :mod:`experiments.sweep` inside a Ray worker.

:func:`trainable` runs :func:`experiments.trial.run_trial` from the trial's last checkpoint, if any, reports
its progress to Tune and puts the result file in its final checkpoint; a trial restored after it finished
reports that result again. With a wandb project in the trial's config, the trial is also a wandb run
mirroring its TensorBoard logs.
"""

from __future__ import annotations

import hashlib
import logging
import tempfile
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

from experiments.result_files import read_result
from experiments.result_store import write_result
from experiments.sweep_progress import spec_from_json
from experiments.sweep_results import RESULT, finished, result_path
from experiments.trial import TrialSpec, progress_metrics, run_trial

#: Default number of checkpoints per trial when ``--checkpoint-every`` is not given.
CHECKPOINTS_PER_TRIAL = 10


def default_checkpoint_every(spec: TrialSpec) -> int:
    """About :data:`CHECKPOINTS_PER_TRIAL` checkpoints per trial, on episode boundaries (0 for short runs)."""
    horizon = spec.horizon
    return max(spec.timesteps // CHECKPOINTS_PER_TRIAL // horizon, 1) * horizon if spec.timesteps > horizon else 0


def _start_wandb(spec: TrialSpec, config: Mapping[str, Any], folder: Path) -> Any:
    """A wandb run named after the trial (resumed under the same id after a restart), mirroring TensorBoard."""
    import wandb

    run_id = hashlib.sha1(f"{config['experiment']}/{spec.run_name}".encode()).hexdigest()[:16]
    return wandb.init(
        project=config["wandb_project"],
        group=config["experiment"],
        name=spec.run_name,
        id=run_id,
        resume="allow",
        config=asdict(spec),
        dir=str(folder),
        sync_tensorboard=True,
        reinit="finish_previous",
    )


def trainable(config: dict[str, Any]) -> None:
    """One Tune trial: :func:`run_trial` from the last checkpoint, if any; the result goes in the final checkpoint."""
    from ray import tune

    logging.getLogger("ray.train").setLevel(logging.WARNING)  # no line per persisted checkpoint
    spec = spec_from_json(config["spec"])
    folder = Path(tune.get_context().get_trial_dir())
    every = int(config.get("checkpoint_every") or 0) or default_checkpoint_every(spec)

    def report(metrics: dict[str, Any], checkpoint: Path | None) -> None:
        tune.report(metrics, checkpoint=None if checkpoint is None else tune.Checkpoint.from_directory(checkpoint))

    kept = _result_kept(spec, config)
    if kept is not None:  # finished before the driver went down, after Tune's last snapshot of the experiment
        tune.report({**final_metrics(spec, kept), "restored_final": 1})
        return
    with tempfile.TemporaryDirectory(prefix="sweep-trial-") as scratch:
        restored = Path(scratch) / "checkpoint"
        checkpoint = tune.get_checkpoint()
        if checkpoint is not None:
            checkpoint.to_directory(str(restored))
            if (restored / RESULT).is_file():  # finished before the driver went down: report it again
                result = read_result(restored / RESULT)
                tune.report({**final_metrics(spec, result), "restored_final": 1}, checkpoint=checkpoint)
                return
        run = _start_wandb(spec, config, folder) if config.get("wandb_project") else None
        try:
            result = run_trial(
                spec,
                None,
                1,
                checkpoint_every=every if spec.trained else 0,
                checkpoint_dir=restored,
                report=report,
                tensorboard_log=folder / "tensorboard",
            )
            final = Path(scratch) / "final"
            write_result(final / RESULT, result)
            tune.report(final_metrics(spec, result), checkpoint=tune.Checkpoint.from_directory(final))
        finally:
            if run is not None:
                run.finish()


def _result_kept(spec: TrialSpec, config: Mapping[str, Any]) -> dict[str, Any] | None:
    """The trial's result file in the sweep's results tree (``config["results"]``, where this worker sees it),
    if one of exactly this spec is there; else None.

    A resumed sweep restarts every trial that Tune's last experiment snapshot had not seen finish. The driver
    copies each finished trial's result into the results tree before it resumes, so a trial found there is
    reported again instead of being trained a second time from an earlier checkpoint."""
    results = config.get("results")
    if not results or not finished(Path(results), config["experiment"], spec):
        return None
    return read_result(result_path(Path(results), config["experiment"], spec))


def final_metrics(spec: TrialSpec, result: Mapping[str, Any]) -> dict[str, Any]:
    """The last report of a trial: its progress metrics and the final evaluation means."""
    metrics = progress_metrics(spec, spec.timesteps, result["history"], result["curve"])
    return {**metrics, **{f"final_{key}": value for key, value in result["summary"].items()}, "finished": 1}
