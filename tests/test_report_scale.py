"""experiments.report_scale: configurations set against the oracle bounds on the oracles' own episodes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import star_ris_uvaa
from experiments import claims
from experiments.report_scale import scale_section, scale_table


def _result(algo: str, rewards: dict[int, float], timesteps: int) -> dict[str, Any]:
    return {
        "spec": {"algo": algo, "timesteps": timesteps},
        "episodes": [{"seed": seed, "episode_reward": value} for seed, value in rewards.items()],
    }


def _oracle(causal: float, full: float) -> dict[str, Any]:
    bound = {"seeds": [200000, 200001], "mean": {}}
    return {
        "options": {"draws": 3},
        "oracles": {
            "full_atso": {**bound, "mean": {"episode_reward": full}},
            "causal_atso": {**bound, "mean": {"episode_reward": causal}},
        },
    }


def test_rewards_are_taken_on_the_oracles_episodes_and_shared_out() -> None:
    # two HMCD seeds: (100 + 300) / 2 and (200 + 400) / 2 on episodes 200000-200001 -> 250; episode 200002 is
    # not the oracles' and does not count
    hmcd = claims.Config(
        "hmcd",
        "hmcd",
        None,
        [
            _result("hmcd", {200000: 100.0, 200001: 300.0, 200002: 9e9}, 20_000),
            _result("hmcd", {200000: 200.0, 200001: 400.0, 200002: 9e9}, 20_000),
        ],
    )
    hover = claims.Config("hover", "hover", None, [_result("hover", {200000: 50.0, 200001: 50.0}, 0)])
    elsewhere = claims.Config("sal", "sal", None, [_result("sal", {100000: 1.0, 100001: 1.0}, 20_000)])
    lines = scale_table([hover, hmcd, elsewhere], _oracle(causal=500.0, full=1000.0))
    assert lines[2:] == [
        "| full-knowledge oracle (`full_atso`) | - | 1000.0 | 200% | 100% |",
        "| causal oracle (`causal_atso`) | - | 500.0 | 100% | 50% |",
        "| hmcd (learner) | 2 | 250.0 | 50% | 25% |",
        "| hover (scripted) | 1 | 50.0 | 10% | 5% |",
    ]


def test_only_experiments_with_a_scenario_and_its_oracle_file_get_a_scale(tmp_path: Path) -> None:
    hover = claims.Config("hover", "hover", None, [_result("hover", {200000: 50.0, 200001: 50.0}, 0)])
    assert scale_section("convergence", [hover], tmp_path) == []  # no oracle file
    (tmp_path / "oracle_default.json").write_text(json.dumps(_oracle(500.0, 1000.0)))
    assert scale_section("uav_count", [hover], tmp_path) == []  # no scenario with oracle bounds
    section = scale_section("convergence", [hover], tmp_path)
    assert "episodes 200000-200001 only (2 episodes" in section[1] and section[-1].startswith("| hover (scripted)")


def test_a_swept_experiment_gets_one_scale_per_value_against_that_scenarios_oracles(tmp_path: Path) -> None:
    """uav_count at N_M = 4 against oracle_uav4.json, at the default N_M = 8 against oracle_default.json; a value
    without an oracle file, or whose configurations never ran the oracles' episodes, gets none."""
    (tmp_path / "oracle_uav4.json").write_text(json.dumps(_oracle(400.0, 800.0)))
    (tmp_path / "oracle_default.json").write_text(json.dumps(_oracle(500.0, 1000.0)))
    (tmp_path / "oracle_ris70.json").write_text(json.dumps(_oracle(500.0, 1000.0)))
    held_out = {200000: 100.0, 200001: 100.0}
    configs = [
        claims.Config("hmcd_N_M=4", "hmcd", 4.0, [_result("hmcd", held_out, 20_000)]),
        claims.Config("hover_N_M=8", "hover", 8.0, [_result("hover", held_out, 0)]),
        claims.Config("hover_N_M=12", "hover", 12.0, [_result("hover", held_out, 0)]),  # no oracle_uav12.json
    ]
    section = scale_section("uav_count", configs, tmp_path)
    openings = [line for line in section if "The scale" in line]
    assert len(openings) == 2
    assert openings[0].startswith("**N_M = 4.** The scale") and "`oracle_uav4.json`" in openings[0]
    assert openings[1].startswith("**N_M = 8.** The scale") and "`oracle_default.json`" in openings[1]
    assert "| hmcd_N_M=4 (learner) | 1 | 100.0 | 25% | 12% |" in section
    assert "| hover_N_M=8 (scripted) | 1 | 100.0 | 20% | 10% |" in section
    tuning = [claims.Config("hover_N_S=70", "hover", 70.0, [_result("hover", {100000: 1.0, 100001: 1.0}, 0)])]
    assert scale_section("ris_size", tuning, tmp_path) == []  # the oracles' episodes were never run
    # an oracle run still under way: the file holds the full-knowledge oracle only
    partial = _oracle(500.0, 1000.0)
    del partial["oracles"]["causal_atso"]
    (tmp_path / "oracle_uav4.json").write_text(json.dumps(partial))
    assert all("oracle_uav4" not in line for line in scale_section("uav_count", configs, tmp_path))


def test_swept_values_name_the_scenarios_of_the_references() -> None:
    from experiments.references import SCENARIOS
    from experiments.report_scale import SWEPT_EXPERIMENTS, swept_scenario
    from experiments.sweep_specs import EXPERIMENTS

    for name in SWEPT_EXPERIMENTS:
        experiment = EXPERIMENTS[name]
        for value in experiment.values:
            scenario = swept_scenario(name, float(value))
            assert scenario in SCENARIOS, (name, value)
            # the experiment's scenario at that value is the references' scenario of that name
            (spec,) = experiment.specs([0], 0, values=[value], algos=["hover"])
            swept = star_ris_uvaa.ScenarioConfig.from_kwargs(**spec.env_kwargs)
            assert swept == star_ris_uvaa.ScenarioConfig.from_kwargs(**SCENARIOS[scenario]), (name, value)
