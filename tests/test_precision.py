"""The precision study: best_scripted perturbed one way at a time (experiments/precision.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from experiments import precision
from experiments.evaluation import evaluate
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.scripted_family import BestScriptedPolicy, FormationMemory

SHORT: dict[str, Any] = {"horizon": 12}


def test_level_zero_is_best_scripted_exactly() -> None:
    config = ScenarioConfig(**SHORT)
    reference = evaluate(BestScriptedPolicy(config), SHORT, [100_000])[0]["episode_reward"]  # type: ignore[arg-type]
    for perturbation in precision.PERTURBATIONS:
        assert precision.episode_rewards(SHORT, [100_000], perturbation, 0.0) == [reference]


def test_position_error_has_the_stated_spread() -> None:
    """The flown displacement differs from best_scripted's by N(0, sigma^2) per axis: the sample standard
    deviation of 8 UAVs x 3 axes x 60 draws lies within 10% of sigma (its relative standard error is 2.6%)."""
    config, sigma = ScenarioConfig(), 0.05
    plain, perturbed = BestScriptedPolicy(config), precision.PerturbedBestScripted(config, "position", sigma, seed=3)
    rng = np.random.default_rng(0)
    users = np.array([[1300.0, 1300.0], [1400.0, 1350.0]])
    errors = []
    for _ in range(60):
        # every UAV about 5 m from its slot: below the speed caps, so no clipping hides the error
        centre = np.array([1350.0, 1420.0, 70.0])
        positions = centre + rng.normal(scale=5.0, size=(config.n_uavs, 3))
        moves = []
        for policy in (plain, perturbed):
            actions = policy.formation_actions(positions, users, FormationMemory(users.copy()))
            speed, heading, climb = actions[:, 1], actions[:, 2], actions[:, 3]
            moves.append(np.column_stack([speed * np.cos(heading), speed * np.sin(heading), climb]) * config.slot_s)
        errors.append(moves[1] - moves[0])
    spread = float(np.std(np.concatenate(errors)))
    assert spread == pytest.approx(sigma, rel=0.10)


def test_axis_is_turned_by_the_stated_angle() -> None:
    config = ScenarioConfig()
    centre, users = np.array([1350.0, 1420.0, 70.0]), np.array([[1300.0, 1300.0], [1400.0, 1350.0]])
    axis = BestScriptedPolicy(config).line_axis(centre, users)
    for degrees in (0.5, 5.0, 90.0):
        turned = precision.PerturbedBestScripted(config, "axis", degrees, seed=1).line_axis(centre, users)
        assert np.linalg.norm(turned) == pytest.approx(1.0)
        assert np.degrees(np.arccos(np.clip(turned @ axis, -1.0, 1.0))) == pytest.approx(degrees, abs=1e-6)


def test_excitation_error_lowers_weights_within_bounds() -> None:
    config = ScenarioConfig()
    policy = precision.PerturbedBestScripted(config, "excitation", 0.3, seed=2)
    users = np.array([[1300.0, 1300.0], [1400.0, 1350.0]])
    positions = np.array([1350.0, 1420.0, 70.0]) + np.arange(config.n_uavs)[:, None] * np.array([1.0, 0.0, 0.0])
    weights = policy.formation_actions(positions, users, FormationMemory(users.copy()))[:, 0]
    assert np.all((weights >= 0.0) & (weights <= 1.0)) and np.all(weights < 1.0)


def test_large_errors_lose_the_formation_gain() -> None:
    """Half a metre of position error, or an arbitrary axis, takes best_scripted below 60% of itself."""
    seeds = [100_000, 100_001]
    base = np.mean(precision.episode_rewards(SHORT, seeds, "position", 0.0))
    assert np.mean(precision.episode_rewards(SHORT, seeds, "position", 0.5)) < 0.6 * base
    assert np.mean(precision.episode_rewards(SHORT, seeds, "axis", 90.0)) < 0.6 * base


def test_measure_writes_its_file_and_table(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(precision.SCENARIOS, "short", SHORT)
    result = precision.measure("short", 1, {"position": [0.0, 0.1]}, folder=tmp_path)
    stored = json.loads((tmp_path / "precision_short.json").read_text())
    assert stored["rows"] == result["rows"] and stored["seeds"] == [100_000]
    assert [row["level"] for row in stored["rows"]] == [0.0, 0.1]
    text = precision.table(result)
    assert "| position (sigma, m) | 0 |" in text and "100%" in text


@pytest.mark.parametrize(
    ("perturbation", "level", "message"),
    [
        ("wobble", 0.1, "perturbation must be one of"),
        ("position", -0.1, "level of 'position'"),
        ("axis", 120.0, "level of 'axis'"),
        ("excitation", float("nan"), "level of 'excitation'"),
    ],
)
def test_bad_perturbations_are_refused(perturbation: str, level: float, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        precision.PerturbedBestScripted(ScenarioConfig(), perturbation, level)


def test_cli_refuses_bad_levels(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        precision.main(["--axis", "100"])
    assert "--axis levels must be finite" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        precision.main(["--episodes", "0"])
    assert "--episodes must be >= 1" in capsys.readouterr().err
