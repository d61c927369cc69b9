"""The sweep's in-process mode (``--workers 0``): the same trials, through :func:`experiments.trial.run_trial`,
one after another in the driver, with the result files and summary of a Ray sweep and no Ray at all."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from experiments import sweep
from experiments.commands import sweep as sweep_command
from experiments.result_files import read_result
from experiments.sweep_results import result_path
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO
from experiments.trial import run_trial


@pytest.fixture(autouse=True)
def _no_ray(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any, **kwargs: Any) -> bool:
        raise AssertionError("Ray was started")

    monkeypatch.setattr(sweep, "init_ray", refuse)


def test_workers_0_runs_the_trials_here_into_the_sweep_layout(tmp_path: Path) -> None:
    results = tmp_path / "results"
    argv = ["convergence", "--quick", "--algos", "random", "hover", "--seeds", "0", "1", "--workers", "0"]
    summary = sweep_command.main(
        [*argv, "--eval-episodes", "2", "--results", str(results), "--storage", str(tmp_path / "t")]
    )
    assert summary["tune_experiment"] is None and not (tmp_path / "t").exists()  # no Tune experiment
    assert [(t["run_name"], t["status"]) for t in summary["trials"]] == [
        ("random_seed0", "finished"),
        ("random_seed1", "finished"),
        ("hover_seed0", "finished"),
        ("hover_seed1", "finished"),
    ]
    assert json.loads((results / "convergence" / "summary.json").read_text())["result_files"] == 4
    specs = EXPERIMENTS["convergence"].specs(
        [0, 1], 100, algos=["random", "hover"], env_kwargs=QUICK_SCENARIO, params=QUICK_PARAMS, eval_episodes=2
    )
    for spec in specs:  # each file is the trial's, as run_trial makes it anywhere
        path = result_path(results, "convergence", spec)
        assert (path.parent / "series.json.xz").is_file()
        stored, again = read_result(path), run_trial(spec)
        assert stored["episodes"] == again["episodes"] and stored["spec"] == again["spec"]
