"""The sweep driver's progress: one line per trial state change, a progress bar, and each finished trial's
result file copied out of its Tune checkpoint as soon as Tune reports it (:class:`SweepProgress`)."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from experiments.result_store import write_result
from experiments.sweep_results import RESULT, finished, result_path
from experiments.sweep_storage import read_checkpoint_result
from experiments.trial import TrialSpec


def spec_from_json(data: Mapping[str, Any]) -> TrialSpec:
    """A :class:`TrialSpec` from its ``asdict`` form (a Tune config or a result file's ``spec``)."""
    fields: dict[str, Any] = {
        key: (dict(value) if isinstance(value, Mapping) else value) for key, value in data.items()
    }
    return TrialSpec(**fields)


class SweepProgress:
    """Tune callback: one line per trial state change, a progress bar, result files copied as trials finish.

    Built by :func:`progress_callback` (it subclasses ``ray.tune.Callback`` there, so that importing this
    module does not import Ray). Counts come from Tune's trial list, so a restored sweep counts right.
    """

    def __init__(self, results: Path, experiment: str, total: int = 0, stream: Any = None) -> None:
        self.results = results
        self.experiment = experiment
        self.total = total  # Tune creates the trials of a grid lazily: len(trials) grows as they start
        self.stream = stream
        self._bar: Any = None
        self.copied: set[str] = set()

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_bar": None, "stream": None}  # Tune pickles its callbacks with the experiment

    def _line(self, trials: Sequence[Any], trial: Any, text: str) -> None:
        from tqdm import tqdm

        done = sum(t.status in ("TERMINATED", "ERROR") for t in trials)
        total = max(self.total, len(trials))
        if self._bar is None:
            self._bar = tqdm(
                disable=None,  # drawn on a terminal only; the lines below are always written
                total=total,
                desc=self.experiment,
                unit="trial",
                file=self.stream or sys.stderr,
                dynamic_ncols=True,
                leave=True,
            )
        self._bar.total = total
        self._bar.n = done
        self._bar.refresh()
        name = spec_from_json(trial.config["spec"]).run_name
        stamp = time.strftime("%H:%M:%S")
        self._bar.write(f"{stamp} [{done}/{total}] {name}: {text}", file=self.stream or sys.stdout)

    def on_trial_start(self, iteration: int, trials: Sequence[Any], trial: Any, **info: Any) -> None:
        kept = finished(self.results, self.experiment, spec_from_json(trial.config["spec"]))
        self._line(trials, trial, "finished before the sweep stopped, its result file kept" if kept else "running")

    def on_trial_restore(self, iteration: int, trials: Sequence[Any], trial: Any, **info: Any) -> None:
        self._line(trials, trial, "restored from its checkpoint")

    def on_trial_recover(self, iteration: int, trials: Sequence[Any], trial: Any, **info: Any) -> None:
        self._line(trials, trial, f"failed ({trial.run_metadata.num_failures} so far), restarting from its checkpoint")

    def on_trial_error(self, iteration: int, trials: Sequence[Any], trial: Any, **info: Any) -> None:
        self._line(trials, trial, f"ERROR, gave up (see {trial.path})")

    def on_trial_complete(self, iteration: int, trials: Sequence[Any], trial: Any, **info: Any) -> None:
        metrics = trial.last_result or {}
        reward = metrics.get("final_episode_reward")
        self._line(trials, trial, "finished" + (f", evaluation reward {reward:.2f}" if reward is not None else ""))

    def on_checkpoint(self, iteration: int, trials: Sequence[Any], trial: Any, checkpoint: Any, **info: Any) -> None:
        copy_result(checkpoint, self.results, self.experiment)

    def on_experiment_end(self, trials: Sequence[Any], **info: Any) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def progress_callback(results: Path, experiment: str, total: int) -> Any:
    """A ``ray.tune.Callback`` instance of :class:`SweepProgress`."""
    from ray import tune

    cls = type("SweepProgressCallback", (SweepProgress, tune.Callback), {})
    return cls(results, experiment, total)


def copy_result(checkpoint: Any, results: Path, experiment: str) -> Path | None:
    """Copy a final checkpoint's ``result.json`` and its history sidecar (local folder or URI) to the results
    tree; None if not final."""
    path = f"{checkpoint.path.rstrip('/')}/{RESULT}"
    info = checkpoint.filesystem.get_file_info(path)
    if info.type.name != "File":
        return None
    result = read_checkpoint_result(checkpoint.filesystem, path)
    target = result_path(results, experiment, spec_from_json(result["spec"]))
    write_result(target, result)
    return target
