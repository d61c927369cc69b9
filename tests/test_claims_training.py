"""The Fig. 2(a)-(b) and ablation claims (experiments/claims_training.py) get the verdicts their data imply."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from experiments import claims, claims_training, report, stats, verdicts
from experiments.result_store import write_result
from experiments.sweep_results import result_path
from experiments.sweep_specs import EXPERIMENTS
from tests.result_fixtures import result_file

REFERENCES = {"best_scripted": 45.0, "hover": 30.0, "toward_ris": 40.0, "random": 20.0}


def _write(root: Path, name: str, truth: dict[str, dict[str, float]], algos: list[str]) -> None:
    """Result files of ``name`` for ``algos``, each label's means from ``truth`` (references: a fixed row)."""
    rng = np.random.default_rng(0)
    for spec in EXPERIMENTS[name].specs(range(5), 1000, algos=algos, eval_episodes=4):
        row = truth.get(spec.label) or {"episode_reward": REFERENCES[spec.algo], "rate_mbps": 2.0, "energy_kj": 9.0}
        write_result(result_path(root, name, spec), result_file(spec, row, rng, noise=0.02))


def _rows(root: Path, name: str, check: Any) -> dict[str, claims.ClaimRow]:
    configs = claims.configurations(name, report.load_results(root)[name])
    return {row.claim: row for row in check(configs, "default")}


@pytest.fixture(autouse=True)
def _fewer_bootstrap_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(stats, "REPS", 200)


def _reward(value: float, energy: float = 10.0, rate: float = 3.0) -> dict[str, float]:
    return {"episode_reward": value, "rate_mbps": rate, "energy_kj": energy}


def test_learning_rate_claims(tmp_path: Path) -> None:
    """7e-4 ends at 200, 3e-3 at 150, 1e-4 at 100; the training histories rise linearly to those values, so
    the area under the curve orders them the same way."""
    truth = {"hmcd_lr=0.0007": _reward(200.0), "hmcd_lr=0.003": _reward(150.0), "hmcd_lr=0.0001": _reward(100.0)}
    _write(tmp_path, "lr", truth, list(EXPERIMENTS["lr"].algos))
    rows = _rows(tmp_path, "lr", claims_training.lr_claims)
    assert [row.verdict for row in rows.values()] == [verdicts.CONTRADICTED, verdicts.REPRODUCED, verdicts.REPRODUCED]
    faster = rows["A higher learning rate converges faster (3e-3 above 7e-4, area under the training curve)"]
    assert faster.measured.startswith("mean training reward: hmcd_lr=0.003 ")
    assert "hmcd_lr=0.003 - hmcd_lr=0.0007 -" in faster.measured
    assert faster.gate == "2 of 2 pass"  # the references run once, without a learning rate, count at every value
    best = rows["Learning rate 7e-4 ends highest of 7e-4, 3e-3, 1e-4 (final reward)"]
    assert "hmcd_lr=0.0007 - hmcd_lr=0.003 49." in best.measured


def test_discount_factor_claims(tmp_path: Path) -> None:
    """0.999 rises to 300, 0.90 to 200: faster at first, and its late training rewards spread more (the same
    relative noise on a steeper rise)."""
    truth = {"hmcd_gamma=0.999": _reward(300.0), "hmcd_gamma=0.9": _reward(200.0), "hmcd_gamma=0.99": _reward(250.0)}
    _write(tmp_path, "gamma", truth, list(EXPERIMENTS["gamma"].algos))
    rows = _rows(tmp_path, "gamma", claims_training.gamma_claims)
    assert [row.verdict for row in rows.values()] == [verdicts.REPRODUCED, verdicts.REPRODUCED]


def test_ablation_claims(tmp_path: Path) -> None:
    truth = {
        "hmcd": _reward(225.0, energy=10.0, rate=3.0),
        "hmcd_no_attention": _reward(150.0, energy=12.0, rate=2.8),
        "hmcd_no_velocity": _reward(225.0, energy=10.0, rate=3.0),  # eq. 29 changes nothing here
        "hmcd_ris_fixed": _reward(180.0, energy=10.0, rate=2.0),
    }
    _write(tmp_path, "ablation", truth, [*truth, "best_scripted", "hover"])
    rows = _rows(tmp_path, "ablation", claims_training.ablation_claims)
    assert {claim: row.verdict for claim, row in rows.items()} == {
        "The self-attention critic raises HMCD's reward (HMCD vs hmcd_no_attention)": verdicts.REPRODUCED,
        "The self-attention critic lowers HMCD's energy (HMCD vs hmcd_no_attention)": verdicts.REPRODUCED,
        "Eq. 29 raises HMCD's reward (HMCD vs hmcd_no_velocity)": verdicts.INCONCLUSIVE,
        "Eq. 29 lowers HMCD's energy (HMCD vs hmcd_no_velocity)": verdicts.INCONCLUSIVE,
        "ATSO raises the sum rate over a fixed STAR-RIS (HMCD with each)": verdicts.REPRODUCED,
    }
    assert (
        "hmcd_no_attention - hmcd"
        in rows["The self-attention critic lowers HMCD's energy (HMCD vs hmcd_no_attention)"].measured
    )


def test_missing_configurations_are_not_run(tmp_path: Path) -> None:
    _write(tmp_path, "ablation", {"hmcd": _reward(225.0)}, ["hmcd", "hover"])
    rows = _rows(tmp_path, "ablation", claims_training.ablation_claims)
    assert {row.verdict for row in rows.values()} == {verdicts.NOT_RUN}
    assert {row.verdict for row in claims_training.lr_claims([], "default")} == {verdicts.NOT_RUN}
    assert {row.verdict for row in claims_training.gamma_claims([], "default")} == {verdicts.NOT_RUN}


def test_early_speed_and_late_fluctuation_on_known_histories() -> None:
    """Eight training episodes per seed: the first 25% (2 episodes) and the last 25% (2 episodes)."""
    rewards = [[0.0, 2.0, 4.0, 4.0, 4.0, 4.0, 1.0, 3.0], [2.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]]
    results = [{"history": [{"episode_reward": r} for r in seed]} for seed in rewards]
    config = claims.Config("hmcd_gamma=0.9", "hmcd", 0.9, results)  # type: ignore[arg-type]
    np.testing.assert_allclose(claims_training.early_speed(config), [1.0, 2.0])
    np.testing.assert_allclose(claims_training.late_fluctuation(config), [float(np.std([1.0, 3.0], ddof=1)), 0.0])
