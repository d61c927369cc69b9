"""experiments.report_scale: configurations set against the oracle bounds on the oracles' own episodes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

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
