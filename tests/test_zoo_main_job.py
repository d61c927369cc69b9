"""The main job (``make train``) end to end on a tiny budget: trains, compares, plots, reports."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch as th

from experiments.commands import train as train_command
from experiments.evaluation import EVAL_SEED_BASE


@pytest.fixture(autouse=True)
def _isolated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)


def test_main_job_writes_table_figures_and_results(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "job"
    report = train_command.main(
        [
            "--timesteps",
            "40",
            "--eval-episodes",
            "2",
            "--out",
            str(out),
            "n_uavs=2",
            "ris_rows=2",
            "ris_cols=3",
            "horizon=10",
        ]
    )
    printed = capsys.readouterr().out
    assert "sum rate Mbit/s" in printed and "HMCD " in printed and "RandomAgent " in printed
    for name in ("learning_curve.png", "trajectories.png", "results.json"):
        assert (out / name).stat().st_size > 0
        assert str(out / name) in printed
    results = json.loads((out / "results.json").read_text())
    assert results["eval_seeds"] == [EVAL_SEED_BASE, EVAL_SEED_BASE + 1]
    assert set(results["summary"]) == {"HMCD", "RandomAgent", "hover", "toward_ris", "best_scripted"}
    assert report["summary"]["RandomAgent"]["rate_mbps"]["mean"] > 0
    # HMCD minus each reference, paired by evaluation episode: the mean is the difference of the two means.
    for name in ("RandomAgent", "hover", "toward_ris", "best_scripted"):
        difference = results["hmcd_minus"][name]
        expected = (
            results["summary"]["HMCD"]["episode_reward"]["mean"] - results["summary"][name]["episode_reward"]["mean"]
        )
        assert difference["mean"] == pytest.approx(expected, rel=1e-9, abs=1e-9)
        assert difference["low"] <= difference["mean"] <= difference["high"]
        assert f"HMCD - {name}" in printed
    assert (Path(report["run"]) / "StarRisUvaa-v0.zip").is_file()
