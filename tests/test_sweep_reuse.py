"""A sweep copies the file of a trial that another experiment holds (here under another label) instead of training it
again (:mod:`experiments.sweep_reuse`): ``lr``'s ``hmcd_lr=0.0007`` and ``gamma``'s ``hmcd_gamma=0.9`` are the
convergence study's ``hmcd`` with a default spelled out. The copy must be what training the trial gives."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from experiments import sweep
from experiments.commands import sweep as sweep_command
from experiments.result_files import read_result
from experiments.result_store import SERIES
from experiments.sweep_results import result_path
from experiments.sweep_reuse import REUSED_FROM, equivalent_files
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO
from experiments.trial import TrialSpec, run_trial, same_trial

QUICK = ["--quick", "--seeds", "0", "--workers", "0", "--eval-episodes", "2"]


def _spec(experiment: str, values: list[float] | None, algo: str = "hmcd") -> TrialSpec:
    (spec,) = EXPERIMENTS[experiment].specs(
        [0], 100, values=values, algos=[algo], env_kwargs=QUICK_SCENARIO, params=QUICK_PARAMS, eval_episodes=2
    )
    return spec


@pytest.fixture
def trained(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The run names of the trials the sweep trains (it still trains them)."""
    names: list[str] = []

    def counting(spec: TrialSpec, *args: Any, **kwargs: Any) -> dict[str, Any]:
        names.append(spec.run_name)
        return run_trial(spec, *args, **kwargs)

    monkeypatch.setattr(sweep, "run_trial", counting)
    return names


def _sweep(results: Path, experiment: str, *extra: str) -> dict[str, Any]:
    return sweep_command.main([experiment, *QUICK, "--algos", "hmcd", "--results", str(results), *extra])


def test_a_trial_under_another_label_is_copied_and_is_what_training_gives(tmp_path: Path, trained: list[str]) -> None:
    results = tmp_path / "results"
    _sweep(results, "lr", "--values", "7e-4")
    assert trained == ["hmcd_lr=0.0007_seed0"]
    summary = _sweep(results, "gamma", "--values", "0.9")
    assert trained == ["hmcd_lr=0.0007_seed0"]  # nothing more trained here
    spec = _spec("gamma", [0.9])
    copied = read_result(result_path(results, "gamma", spec))
    assert copied[REUSED_FROM] == "lr/hmcd_lr=0.0007/seed_0"
    assert copied["label"] == copied["spec"]["label"] == "hmcd_gamma=0.9" and same_trial(copied, spec)
    assert summary["trials"] == [
        {
            "run_name": "hmcd_gamma=0.9_seed0",
            "label": "hmcd_gamma=0.9",
            "seed": 0,
            "result": "hmcd_gamma=0.9/seed_0/result.json",
            "status": "finished",
            "reused_from": "lr/hmcd_lr=0.0007/seed_0",
        }
    ]
    _sweep(tmp_path / "trained", "gamma", "--values", "0.9")  # the premise: trained under this label, the same
    assert trained[-1] == "hmcd_gamma=0.9_seed0"
    again = read_result(result_path(tmp_path / "trained", "gamma", spec))
    for key in ("spec", "label", "scenario", "hyperparams", "summary", "episodes", "curve", "history", "tracks"):
        assert copied[key] == again[key], key
    sidecars = [result_path(root, "gamma", spec).parent / SERIES for root in (results, tmp_path / "trained")]
    assert sidecars[0].read_bytes() == sidecars[1].read_bytes()
    source = read_result(result_path(results, "lr", _spec("lr", [7e-4])))
    assert copied["commit"] == source["commit"] and copied["train_seconds"] == source["train_seconds"]


def test_a_copy_of_a_copy_names_the_file_first_trained(tmp_path: Path, trained: list[str]) -> None:
    results = tmp_path / "results"
    _sweep(results, "lr", "--values", "7e-4")
    _sweep(results, "gamma", "--values", "0.9")
    _sweep(results, "convergence")  # gamma/ sorts before lr/: its copy is found first
    assert trained == ["hmcd_lr=0.0007_seed0"]
    copied = read_result(result_path(results, "convergence", _spec("convergence", None)))
    assert copied[REUSED_FROM] == "lr/hmcd_lr=0.0007/seed_0" and copied["label"] == "hmcd"


def test_another_trial_trains_and_no_reuse_trains_every_trial(tmp_path: Path, trained: list[str]) -> None:
    results = tmp_path / "results"
    _sweep(results, "lr", "--values", "7e-4")
    _sweep(results, "gamma", "--values", "0.999")  # another discount: another trial
    assert trained == ["hmcd_lr=0.0007_seed0", "hmcd_gamma=0.999_seed0"]
    summary = _sweep(results, "convergence", "--no-reuse")
    assert trained[-1] == "hmcd_seed0" and REUSED_FROM not in summary["trials"][0]
    assert REUSED_FROM not in read_result(result_path(results, "convergence", _spec("convergence", None)))
    # --no-reuse decides where the trials come from, not which trials run: one command in the summary
    commands = json.loads((results / "convergence" / "summary.json").read_text())["commands"]
    _sweep(results, "convergence")
    assert len(json.loads((results / "convergence" / "summary.json").read_text())["commands"]) == len(commands)


def test_a_source_that_does_not_read_back_is_passed_over_and_the_trial_trains(
    tmp_path: Path, trained: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    results = tmp_path / "results"
    _sweep(results, "lr", "--values", "7e-4")
    sidecar = result_path(results, "lr", _spec("lr", [7e-4])).parent / SERIES
    sidecar.write_bytes(sidecar.read_bytes()[:-10])  # its SHA-256 no longer matches
    _sweep(results, "gamma", "--values", "0.9")
    assert trained == ["hmcd_lr=0.0007_seed0", "hmcd_gamma=0.9_seed0"]
    assert "not reused from" in capsys.readouterr().out
    assert REUSED_FROM not in read_result(result_path(results, "gamma", _spec("gamma", [0.9])))


def test_only_whole_matches_count(tmp_path: Path) -> None:
    """Algorithm, seed, budget, evaluation, scenario and resolved configuration must all agree; the archive and
    the sweep's own folder are not searched; a file that does not parse is passed over."""
    results = tmp_path / "results"
    spec = _spec("convergence", None)
    made = run_trial(spec, result_path(results, "lr", spec).parent)
    assert made["label"] == "hmcd"
    assert [path.parts[-4] for _, path in equivalent_files(results, "gamma", [_spec("gamma", [0.9])])] == ["lr"]
    assert equivalent_files(results, "lr", [_spec("lr", [7e-4])]) == []  # its own folder
    for other in (
        _spec("gamma", [0.999]),
        TrialSpec(**{**spec.__dict__, "seed": 1}),
        TrialSpec(**{**spec.__dict__, "timesteps": 120}),
        TrialSpec(**{**spec.__dict__, "eval_seed_start": 7}),
        TrialSpec(**{**spec.__dict__, "env_kwargs": {**spec.env_kwargs, "n_uavs": 3}}),
        TrialSpec(**{**spec.__dict__, "algo": "masac"}),
    ):
        assert equivalent_files(results, "gamma", [other]) == [], other
    archived = results / "archive" / "old" / "hmcd" / "seed_0"
    archived.parent.mkdir(parents=True)
    result_path(results, "lr", spec).parent.rename(archived)
    assert equivalent_files(results, "gamma", [_spec("gamma", [0.9])]) == []
    broken = result_path(results, "lr", spec)
    broken.parent.mkdir(parents=True)
    broken.write_text("{not json")
    assert equivalent_files(results, "gamma", [_spec("gamma", [0.9])]) == []
