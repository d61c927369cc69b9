"""The precision study: best_scripted perturbed one way at a time (experiments/precision.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from experiments import precision
from experiments.commands import precision as precision_command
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
        ("off_line", 1.5, "level of 'off_line': a number of UAVs must be a whole number"),
        ("off_line", 9.0, "n_uavs = 8"),
    ],
)
def test_bad_perturbations_are_refused(perturbation: str, level: float, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        precision.PerturbedBestScripted(ScenarioConfig(), perturbation, level)


def test_cli_refuses_bad_levels(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        precision_command.main(["--axis", "100"])
    assert "--axis: an angle must be <= 90 degrees" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        precision_command.main(["--off_line", "2.5"])
    assert "--off_line: a number of UAVs must be a whole number" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        precision_command.main(["--episodes", "0"])
    assert "--episodes must be >= 1" in capsys.readouterr().err


def test_every_uav_off_the_line_is_the_plateau_position_error() -> None:
    """``off_line`` with all N UAVs draws the errors of ``position`` at OFF_LINE_SIGMA_M: the same episodes;
    with one UAV off, an episode differs from both ends."""
    seeds = [100_000, 100_001]
    n_uavs = ScenarioConfig(**SHORT).n_uavs
    every = precision.episode_rewards(SHORT, seeds, "off_line", float(n_uavs))
    assert every == precision.episode_rewards(SHORT, seeds, "position", precision.OFF_LINE_SIGMA_M)
    one = precision.episode_rewards(SHORT, seeds, "off_line", 1.0)
    assert one != every and one != precision.episode_rewards(SHORT, seeds, "off_line", 0.0)


class _CountingGenerator:
    """A numpy generator that counts its ``normal`` draws."""

    def __init__(self, seed: int) -> None:
        self.generator, self.normal_calls = np.random.default_rng(seed), 0

    def normal(self, *args: Any, **kwargs: Any) -> Any:
        self.normal_calls += 1
        return self.generator.normal(*args, **kwargs)


@pytest.mark.parametrize(("perturbation", "level"), [("axis", 2.0), ("excitation", 0.1), ("off_line", 3.0)])
def test_each_perturbation_draws_only_its_own_errors(perturbation: str, level: float) -> None:
    """The axis is turned once per episode; the excitation error and the off-line UAVs' position error are drawn
    once per slot. An excitation error leaves the flight alone, and off-line errors move only the first k UAVs
    (a turned axis once also moved UAVs off their displacements)."""
    config = ScenarioConfig()
    plain, policy = BestScriptedPolicy(config), precision.PerturbedBestScripted(config, perturbation, level, seed=0)
    counter = _CountingGenerator(0)
    policy.rng = counter  # type: ignore[assignment]
    users = np.array([[1300.0, 1300.0], [1400.0, 1350.0]])
    positions = np.array([1350.0, 1420.0, 70.0]) + np.arange(config.n_uavs)[:, None] * np.array([1.0, 0.0, 0.0])
    slots = 3
    for _ in range(slots):
        moved = policy.formation_actions(positions, users, FormationMemory(users.copy()))
        if perturbation != "axis":
            unperturbed = plain.formation_actions(positions, users, FormationMemory(users.copy()))
            flight_kept = (slice(None), slice(1, None)) if perturbation == "excitation" else (slice(int(level), None),)
            np.testing.assert_array_equal(moved[flight_kept], unperturbed[flight_kept])
    assert counter.normal_calls == (1 if perturbation == "axis" else slots)
