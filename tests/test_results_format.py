"""``python -m experiments results-format``: result files and summaries of an older format, converted once.

The older layouts are those of the sweeps still running from an older checkout: the training history and
tracks inline in ``result.json``, no recorded scenario, resolved zoo configuration or ``eval_seed_start``
in the oldest files, a scenario or zoo configuration without the fields added since, and summaries naming
the Tune storage and results folders of the machine they ran on.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from result_fixtures import as_stored, edit, result_file, whole_result, write_experiment

from experiments import results_format, sweep_results
from experiments.__main__ import main as front_door
from experiments.commands import results_format as results_format_command
from experiments.result_files import OlderFormatError, ResultFileError, read_result
from experiments.result_store import SERIES, SERIES_FORMAT
from experiments.sweep_specs import EXPERIMENTS
from experiments.trial import TrialSpec, recorded_hyperparams, resolved_hyperparams, resolved_scenario, same_trial


def truth(algo: str, value: float | None) -> dict[str, float]:
    return {"episode_reward": {"hmcd": 300.0, "random": 150.0}.get(algo, 200.0), "rate_mbps": 4.0, "energy_kj": 120.0}


def old_files(root: Path) -> tuple[list[Path], list[dict[str, Any]]]:
    """convergence: hmcd seeds 0-1, random seed 0, rewritten in the older layouts; and today's results."""
    paths = write_experiment(root, "convergence", truth, seeds=(0, 1), algos=["hmcd", "random"])[:3]
    today = [read_result(path) for path in paths]
    for index, path in enumerate(paths):
        data = whole_result(path)  # history and tracks inline
        (path.parent / SERIES).unlink()
        if index == 0:  # the oldest: no scenario, zoo configuration, eval_seed_start, checkpointing
            for key in ("scenario", "hyperparams", "checkpoint_every", "resumed_at"):
                del data[key]
            del data["spec"]["eval_seed_start"]
        else:  # a scenario and a zoo configuration without the fields added since
            del data["scenario"]["separation_constraint"], data["scenario"]["array_model"]
            for key in ("velocity_transition_fraction", "clip_target_q"):
                data["hyperparams"].pop(key, None)
        path.write_text(json.dumps(data))
    return paths, today


def old_summary(folder: Path) -> Path:
    argv = ["convergence", "--seeds", "0", "1", "--results", "/work/runs/final/results", "--storage", "/work/ray"]
    summary = {
        "experiment": "convergence",
        "tune_experiment": "/work/ray/convergence-1234abcd",
        "settings": {"argv": argv, "seeds": [0, 1]},
        "commands": [{"argv": argv, "seeds": [0, 1]}],
        "skipped_result_files": [{"path": "/work/runs/final/results/convergence/hmcd/seed_2/result.json"}],
    }
    path = folder / "summary.json"
    path.write_text(json.dumps(summary))
    return path


def test_older_files_are_refused_then_converted_once_with_the_values_the_readers_rebuilt(tmp_path: Path) -> None:
    paths, today = old_files(tmp_path)
    summary = old_summary(tmp_path / "convergence")
    for path in paths:
        with pytest.raises(OlderFormatError, match=f"^{path}: .*python -m experiments results-format PATH"):
            read_result(path)
    assert front_door(["results-format", str(tmp_path / "convergence")]) == 0
    converted = [read_result(path) for path in paths]
    oldest, hmcd_1, random_0 = converted
    # the oldest file: made under the defaults of its time (eq. 21's penalty, no separation hold), its HMCD
    # trained with eq. 29 over the whole run and no target clamp, evaluated from env seed 100000, in one go
    assert oldest["scenario"] == resolved_scenario({"area_constraint": "penalty", "separation_constraint": "penalty"})
    earlier = {"velocity_transition_fraction": 1.0, "clip_target_q": False}
    assert oldest["hyperparams"] == {**resolved_hyperparams(TrialSpec(**today[0]["spec"])), **earlier}
    assert oldest["spec"]["eval_seed_start"] == 100_000 and list(oldest["spec"]) == list(today[0]["spec"])
    assert (oldest["checkpoint_every"], oldest["resumed_at"]) == (0, [])
    # the fields added since a recorded scenario or configuration: the values they had when added
    assert hmcd_1["scenario"] == {**today[1]["scenario"], "separation_constraint": "penalty"}
    assert hmcd_1["hyperparams"] == {**today[1]["hyperparams"], **earlier}
    assert random_0["scenario"]["separation_constraint"] == "penalty" and random_0["hyperparams"] == {}
    # every number as it was: episodes, curve, history, tracks
    for before, after in zip(today, converted):
        for key in ("episodes", "summary", "curve", "history", "tracks", "train_seconds", "commit"):
            assert after[key] == before[key], key
    # the summary: no machine-local path left
    written = json.loads(summary.read_text())
    assert written["tune_experiment"] == "convergence-1234abcd"
    assert written["settings"]["argv"] == ["convergence", "--seeds", "0", "1"] == written["commands"][0]["argv"]
    assert written["skipped_result_files"] == [{"path": "hmcd/seed_2/result.json"}]
    assert "/work" not in summary.read_text()


def test_converting_again_changes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    paths, _ = old_files(tmp_path)
    old_summary(tmp_path / "convergence")
    folder = tmp_path / "convergence"
    assert len(results_format.convert([folder])) == 4  # the three older result files and the summary
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    state = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in files}
    assert results_format.convert([folder]) == [] and results_format.convert([paths[0]]) == []
    assert results_format_command.main([str(folder)]) == 0
    assert "0 file(s) converted, 5 already in today's format" in capsys.readouterr().out
    assert {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()} == state
    # today's files (as the trial writes them) are already in today's format
    fresh = write_experiment(tmp_path / "fresh", "convergence", truth, seeds=(0,), algos=["hmcd"])
    assert results_format.convert(fresh) == []


def format_1(path: Path, data: dict[str, Any]) -> None:
    """``data`` written as format 1 wrote it: ``episodes`` and ``curve`` inline in compact JSON, the history
    and tracks in ``series.json.gz`` (gzip with mtime 0 of JSON with sorted keys), recorded by name and SHA-256."""
    sidecar = gzip.compress(
        json.dumps({"history": data["history"], "tracks": data["tracks"]}, sort_keys=True).encode(), mtime=0
    )
    (path.parent / results_format.SERIES_V1).write_bytes(sidecar)
    (path.parent / SERIES).unlink(missing_ok=True)
    entry = {"name": results_format.SERIES_V1, "sha256": hashlib.sha256(sidecar).hexdigest()}
    record = {key: value for key, value in data.items() if key not in ("history", "tracks", "series_file")}
    path.write_text(json.dumps({**record, "series_file": entry}, separators=(",", ":")))


def test_a_format_1_file_is_refused_then_converted_at_the_stored_precision(tmp_path: Path) -> None:
    """Format 1 (the gzip sidecar of the full-precision history and tracks, episodes and curve inline): the
    reader refuses it; the converter checks its SHA-256, writes today's sidecar (episodes, curve and the
    training reward exactly, the other history metrics to 5 significant digits) and removes the old one."""
    (path,) = write_experiment(tmp_path, "convergence", truth, seeds=(0,), algos=["hmcd"])
    spec = TrialSpec(**read_result(path)["spec"])
    data = result_file(spec, truth("hmcd", None), np.random.default_rng(0), 0.02)
    for index, row in enumerate(data["history"]):  # a reward as the Monitor logs it, a metric at full precision
        row.update(episode_reward=round(row["episode_reward"], 6), energy_kj=120.0 + index / 7)
    format_1(path, data)
    with pytest.raises(OlderFormatError, match=f"^{path}: a sidecar of format 1, not {SERIES_FORMAT} .*results-format"):
        read_result(path)
    damaged = path.parent / results_format.SERIES_V1
    kept = damaged.read_bytes()
    damaged.write_bytes(kept[:-1] + bytes([kept[-1] ^ 1]))
    with pytest.raises(ResultFileError, match=f"^{damaged}: damaged or replaced"):
        results_format.convert([path])
    damaged.write_bytes(kept)
    assert results_format.convert([tmp_path]) == [path] and results_format.convert([tmp_path]) == []
    assert not damaged.exists() and json.loads(path.read_text())["series_file"]["format"] == SERIES_FORMAT
    converted = read_result(path)
    for key in ("episodes", "curve", "summary"):
        assert converted[key] == data[key], key
    assert (converted["history"], converted["tracks"]) == (as_stored(data)["history"], as_stored(data)["tracks"])
    assert [row["episode_reward"] for row in converted["history"]] == [row["episode_reward"] for row in data["history"]]
    energies = np.array([row["energy_kj"] for row in converted["history"]])
    np.testing.assert_allclose(energies, [row["energy_kj"] for row in data["history"]], rtol=0, atol=0.005)
    assert not np.array_equal(energies, [row["energy_kj"] for row in data["history"]])


def test_what_cannot_be_converted_is_named(tmp_path: Path) -> None:
    not_a_result = tmp_path / "x" / "seed_0" / "result.json"
    not_a_result.parent.mkdir(parents=True)
    not_a_result.write_text("[1, 2]")
    with pytest.raises(SystemExit, match=f"not converted:\n{not_a_result}: not a result file"):
        results_format_command.main([str(tmp_path)])
    with pytest.raises(SystemExit, match=r"neither a folder nor a result\.json or summary\.json"):
        results_format_command.main([str(tmp_path / "notes.txt")])


def test_a_result_file_without_its_whole_record_is_refused_not_guessed(tmp_path: Path) -> None:
    """No reader rebuilds what an older file did not record: a file without its scenario, a scenario field,
    its resolved zoo configuration or ``eval_seed_start`` is refused naming the file and the command that
    converts it (``python -m experiments results-format``, the one place that knows the older formats)."""
    spec = EXPERIMENTS["convergence"].specs([0], 1000, algos=["hmcd"])[0]
    legacy = {"spec": json.loads(json.dumps(vars(spec)))}
    with pytest.raises(KeyError):
        same_trial(legacy, spec)
    with pytest.raises(KeyError):
        recorded_hyperparams(legacy)

    (made,) = write_experiment(tmp_path, "convergence", truth, seeds=(0,), algos=["hmcd"])
    edit(made, lambda d: d.pop("scenario"))
    with pytest.raises(ResultFileError, match=f"^{made}: no 'scenario' .*results-format PATH"):
        read_result(made)
    # the sweep stops before it starts rather than retrain over a file it could convert
    specs = EXPERIMENTS["convergence"].specs([0], 1000, eval_episodes=4, algos=["hmcd"])
    with pytest.raises(SystemExit, match=f"(?s){made}: no 'scenario'.*python -m experiments results-format"):
        sweep_results.scan_trials(tmp_path, "convergence", specs)


def test_the_summary_names_no_machine_local_path() -> None:
    """``--storage`` / ``--results`` under the repository are recorded relative to it, elsewhere left out;
    URIs and relative paths stay as given."""
    root = Path("/repo")
    argv = ["convergence", "--storage", "/work/ray-main", "--results", "/repo/results", "--seeds", "0"]
    assert sweep_results.portable_argv(argv, root) == ["convergence", "--results", "results", "--seeds", "0"]
    uri = ["convergence", "--storage=s3://bucket/tune", "--results=results", "--storage", "/repo/runs/tune"]
    assert sweep_results.portable_argv(uri, root) == [*uri[:3], "--storage", "runs/tune"]


def test_a_configuration_is_rebuilt_over_the_zoo_config_of_its_own_commit(tmp_path: Path) -> None:
    """A file without its resolved configuration was trained with the zoo config of the commit it records
    (read from git), not today's; an unknown commit falls back to today's."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=results_format.ROOT, capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    today = (results_format.ROOT / "zoo_configs" / "hmcd.yml").read_text()
    committed = subprocess.run(
        ["git", "show", "HEAD:zoo_configs/hmcd.yml"], cwd=results_format.ROOT, capture_output=True, text=True
    ).stdout
    assert results_format.zoo_config_then("hmcd", head.stdout.strip() + "+dirty") == committed
    assert results_format.zoo_config_then("hmcd", "0123456789abcdef") is None
    spec = json.loads(json.dumps(vars(EXPERIMENTS["convergence"].specs([0], 1000, algos=["hmcd"])[0])))
    if committed == today:  # the working tree's config is HEAD's
        assert results_format._trained_with(spec, head.stdout.strip()) == resolved_hyperparams(TrialSpec(**spec))
    assert results_format._trained_with(spec, "unknown") == resolved_hyperparams(TrialSpec(**spec))
