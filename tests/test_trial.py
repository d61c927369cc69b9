"""One experiment trial: trains through the zoo config, evaluates on the shared seeds, writes one result file."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from experiments.commands.trial import main
from experiments.provenance import git_commit, write_json_atomically
from experiments.result_files import read_result
from experiments.trial import TrialSpec, run_trial

TINY_ENV = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
TINY_PARAMS = {"learning_starts": 40, "batch_size": 16, "policy_kwargs": {"net_arch": [16]}}


def test_a_learner_trial_writes_curve_evaluation_and_tracks(tmp_path: Path) -> None:
    spec = TrialSpec(
        "hmcd", seed=3, timesteps=80, env_kwargs=TINY_ENV, hyperparams=TINY_PARAMS, eval_episodes=3, eval_every=40
    )
    result = run_trial(spec, tmp_path, tensorboard_log=tmp_path / "tb", save_model=True)
    saved = read_result(tmp_path / "result.json")  # the record and its sidecar, checked
    record = json.loads((tmp_path / "result.json").read_text())
    assert "history" not in record and "tracks" not in record and record["series_file"]["name"] == "series.json.xz"
    assert saved["summary"] == pytest.approx(result["summary"])
    assert [row["seed"] for row in saved["episodes"]] == [100_000, 100_001, 100_002]
    assert [point["timesteps"] for point in saved["curve"]] == [40.0, 80.0]
    assert len(saved["history"]) == 80 // TINY_ENV["horizon"]  # one row per training episode
    tracks = np.array(saved["tracks"]["uav_positions"])
    assert tracks.shape == (TINY_ENV["horizon"] + 1, TINY_ENV["n_uavs"], 3)
    assert saved["summary"]["episode_reward"] == pytest.approx(
        np.mean([e["episode_reward"] for e in saved["episodes"]])
    )
    assert saved["commit"] and saved["spec"]["seed"] == 3 and saved["train_seconds"] > 0
    # the whole zoo configuration it trained with: the paper's values from hmcd.yml, the overrides on top
    assert saved["hyperparams"]["learning_rate"] == pytest.approx(7e-4) and saved["hyperparams"]["gamma"] == 0.9
    assert saved["hyperparams"]["policy_kwargs"] == {"net_arch": [16]} and "n_timesteps" not in saved["hyperparams"]
    assert (tmp_path / "model.zip").is_file()
    assert any((tmp_path / "tb").glob("hmcd*_seed3_1/events.*"))
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind


def test_untrained_trials_are_deterministic_and_need_no_training(tmp_path: Path) -> None:
    first = run_trial(TrialSpec("toward_ris", eval_episodes=2, env_kwargs=TINY_ENV))
    again = run_trial(TrialSpec("toward_ris", seed=7, eval_episodes=2, env_kwargs=TINY_ENV))
    assert first["episodes"] == again["episodes"]  # the evaluation seeds, not the trial seed, drive the env
    assert first["history"] == [] and first["curve"] == []
    assert first["summary"]["out_of_bounds"] == 0.0 and first["hyperparams"] == {}


def test_the_command_line_parses_overrides_literally(tmp_path: Path) -> None:
    result = main(
        [
            "--algo",
            "hover",
            "--eval-episodes",
            "1",
            "--env",
            "n_uavs=3",
            "horizon=5",
            "--label",
            "hover-3",
            "--out",
            str(tmp_path),
        ]
    )
    assert result["spec"]["env_kwargs"] == {"n_uavs": 3, "horizon": 5}
    assert result["label"] == "hover-3"


def test_bad_specs_are_clear_errors() -> None:
    with pytest.raises(ValueError, match=r"TrialSpec\.algo must be one of"):
        TrialSpec("ppo")
    with pytest.raises(ValueError, match="eval_episodes >= 1"):
        TrialSpec("hmcd", eval_episodes=0)
    assert TrialSpec("hmcd", hyperparams={"gamma": 0.99}).label == "hmcd[gamma=0.99]"


def test_atomic_json_write_keeps_the_old_file_when_serialisation_fails(tmp_path: Path) -> None:
    path = tmp_path / "result.json"
    write_json_atomically(path, {"ok": 1})
    with pytest.raises(ValueError):
        write_json_atomically(path, {"bad": float("nan")} | {"circular": None} | _circular())
    assert json.loads(path.read_text()) == {"ok": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def _circular() -> dict:
    loop: dict = {}
    loop["self"] = loop
    return {"loop": loop}


def test_a_scripted_reference_named_as_warmup_policy_flies_the_warmup() -> None:
    from experiments.trial import build_policy
    from star_ris_uvaa.scripted import TowardRisPolicy

    spec = TrialSpec("hmcd", env_kwargs=TINY_ENV, hyperparams={**TINY_PARAMS, "warmup_policy": "toward_ris"})
    model = build_policy(spec)
    assert isinstance(model.warmup_policy, TowardRisPolicy) and model.warmup_policy.n_uavs == TINY_ENV["n_uavs"]
    with pytest.raises(ValueError, match="warmup_policy"):
        build_policy(TrialSpec("hmcd", env_kwargs=TINY_ENV, hyperparams={**TINY_PARAMS, "warmup_policy": "nobody"}))


def test_the_code_version_is_dirty_for_code_changes_not_for_result_files(tmp_path: Path) -> None:
    def git(*args: str) -> None:
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "code.py").write_text("x = 1\n")
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "results.md").write_text("old\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=tmp_path, capture_output=True, text=True).stdout.strip()
    assert git_commit(tmp_path) == head
    write_json_atomically(tmp_path / "results" / "convergence" / "hmcd" / "seed_0" / "result.json", {"a": 1})
    (tmp_path / "docs" / "results.md").write_text("regenerated\n")
    assert git_commit(tmp_path) == head  # what the sweep and the report write is not code
    (tmp_path / "code.py").write_text("x = 2\n")
    assert git_commit(tmp_path) == head + "+dirty"
    assert git_commit(tmp_path / "not-a-repository-subfolder-that-does-not-exist") == "unknown"
