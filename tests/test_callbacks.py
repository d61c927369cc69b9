"""Domain metrics: per-episode aggregation of the env's infos and their route into SB3's logger."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, configure

import star_ris_uvaa
from sb3_hmcd import HMCD, RandomAgent
from sb3_hmcd.callbacks import METRIC_UNITS, DomainMetricsCallback, EpisodeMetrics, OptionalWandbCallback

SMALL = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 10}


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Iterator[None]:
    """Small networks run fastest on one thread (and do not fight the other test worker for the cores)."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)


def _info(rate: float, energy: list[float], qos: bool, collisions: list[int], oob: list[bool], ris: float) -> dict:
    return {
        "rate_bps": rate,
        "rate_k_bps": 0.75 * rate,
        "rate_j_bps": 0.25 * rate,
        "energy_j": np.array(energy),
        "qos_met": qos,
        "collisions": np.array(collisions),
        "out_of_bounds": np.array(oob),
        "ris_objective": ris,
    }


def test_episode_metrics_units_and_aggregation() -> None:
    metrics = EpisodeMetrics()
    metrics.add(_info(2e6, [100.0, 200.0], True, [1, 1], [False, True], 1.0))
    metrics.add(_info(4e6, [300.0, 400.0], False, [0, 0], [True, True], 3.0))
    summary = metrics.summary()
    assert summary["rate_mbps"] == pytest.approx(3.0)  # mean over slots, Mbit/s
    assert summary["rate_k_mbps"] == pytest.approx(2.25)
    assert summary["rate_j_mbps"] == pytest.approx(0.75)
    assert summary["energy_kj"] == pytest.approx(1.0)  # swarm total, kJ
    assert summary["energy_per_uav_slot_j"] == pytest.approx(250.0)
    assert summary["qos_rate"] == pytest.approx(0.5)
    assert summary["collisions"] == pytest.approx(1.0)  # one pair, counted by both UAVs
    assert summary["out_of_bounds"] == pytest.approx(3.0)
    assert summary["ris_objective"] == pytest.approx(2.0)
    assert summary["slots"] == 2
    assert set(summary) == set(METRIC_UNITS)
    metrics.reset()
    assert metrics.summary() == {"slots": 0.0}


def test_episode_metrics_skip_missing_keys() -> None:
    metrics = EpisodeMetrics()
    metrics.add({"rate_bps": 1e6})
    assert metrics.summary() == {"rate_mbps": 1.0, "slots": 1.0}


def test_episode_metrics_match_a_real_episode() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    env.reset(seed=0)
    env.action_space.seed(0)
    metrics, rates, energy = EpisodeMetrics(), [], 0.0
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(env.action_space.sample())
        metrics.add(info)
        rates.append(info["rate_bps"])
        energy += float(np.sum(info["energy_j"]))
    summary = metrics.summary()
    assert summary["slots"] == SMALL["horizon"]
    assert summary["rate_mbps"] == pytest.approx(np.mean(rates) / 1e6)
    assert summary["energy_kj"] == pytest.approx(energy / 1e3)
    assert summary["rate_mbps"] == pytest.approx(summary["rate_k_mbps"] + summary["rate_j_mbps"])


def test_callback_logs_every_metric_through_the_logger(tmp_path: Any) -> None:
    env = make_vec_env(lambda: gym.make(star_ris_uvaa.ENV_ID, **SMALL), n_envs=2, seed=0)
    model = HMCD("MlpPolicy", env, learning_starts=20, batch_size=16, seed=0)
    model.set_logger(configure(str(tmp_path / "sb3"), ["csv"]))
    callback = DomainMetricsCallback(log_dir=str(tmp_path / "run"))
    model.learn(60, callback=callback, log_interval=1)

    # 60 steps in all = 30 slots in each of the 2 envs = 3 finished 10-slot episodes per env.
    assert len(callback.history) == 60 // SMALL["horizon"]
    assert all(row["slots"] == SMALL["horizon"] for row in callback.history)
    assert all(not math.isnan(row["episode_reward"]) for row in callback.history)
    with open(tmp_path / "sb3" / "progress.csv") as f:
        columns = next(csv.reader(f))
    for name in METRIC_UNITS:
        if name != "slots":
            assert f"rollout/{name}" in columns
    assert "rollout/attention_entropy" in columns  # HMCD's attention critic exposes it
    assert "train/critic_loss" in columns and "rollout/ep_rew_mean" in columns
    with open(tmp_path / "run" / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(callback.history)
    assert float(rows[-1]["timesteps"]) == 60


def test_callback_without_attention_entropy(tmp_path: Any) -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    model = RandomAgent("MlpPolicy", env, seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    callback = DomainMetricsCallback()
    model.learn(20, callback=callback, log_interval=1)
    assert len(callback.history) == 2
    with open(tmp_path / "progress.csv") as f:
        columns = next(csv.reader(f))
    assert "rollout/rate_mbps" in columns and "rollout/attention_entropy" not in columns


def test_optional_wandb_callback_is_a_noop_without_a_run(monkeypatch: pytest.MonkeyPatch) -> None:
    import wandb

    monkeypatch.setattr(wandb, "run", None)  # a disabled run of another test may linger in this process
    callback = OptionalWandbCallback(gradient_save_freq=0)
    assert not callback.active
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    RandomAgent("MlpPolicy", env, seed=0).learn(10, callback=callback)


def test_reward_terms_and_per_uav_returns_add_up_to_the_episode_reward() -> None:
    """``term_*`` (eq. 21's terms, summed over the episode, mean over UAVs) add up to the team return, which
    is the mean of the per-UAV returns ``return_uav_*`` (the scalar reward is the mean of the agent rewards)."""
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    env.reset(seed=4)
    env.action_space.seed(4)
    metrics, team_return, done = EpisodeMetrics(), 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        metrics.add(info)
        team_return += float(reward)
        done = terminated or truncated
    summary = metrics.summary()
    terms = {name: value for name, value in summary.items() if name.startswith("term_")}
    assert set(terms) == {f"term_{name}" for name in info["reward_terms"]}
    assert sum(terms.values()) == pytest.approx(team_return, rel=1e-9)
    returns = [summary[f"return_uav_{m}"] for m in range(SMALL["n_uavs"])]
    assert np.mean(returns) == pytest.approx(team_return, rel=1e-9)
    assert summary["term_out_of_bounds_penalty"] <= 0.0 and summary["term_rate"] >= 0.0


def test_learner_diagnostics_reach_the_logger() -> None:
    """Q and target scales, log-probabilities and saturation per UAV; zeta and the flown and policy speeds."""
    env = make_vec_env(star_ris_uvaa.ENV_ID, n_envs=1, env_kwargs=SMALL, seed=0)
    model = HMCD("MlpPolicy", env, learning_starts=20, batch_size=16, seed=0, policy_kwargs={"net_arch": [16]})
    values: dict[str, Any] = {}

    class Capture(KVWriter):
        def write(self, key_values: dict[str, Any], *_: Any) -> None:
            values.update(key_values)

        def close(self) -> None:
            pass

    logger = configure(None, [])
    logger.output_formats.append(Capture())
    model.set_logger(logger)
    model.learn(40, callback=DomainMetricsCallback(), log_interval=1)
    for name in ("q_value", "target_q", "log_prob", "actor_saturated_fraction"):
        assert math.isfinite(values[f"train/{name}"])
        assert all(f"train/{name}_uav_{m}" in values for m in range(SMALL["n_uavs"]))
    assert 0.0 <= values["train/actor_saturated_fraction"] <= 1.0
    assert 0.0 < values["rollout/zeta"] <= 1.0  # the progress at the logged steps
    assert 0.0 <= values["rollout/flown_speed_mps"] <= 20.0
    assert 0.0 <= values["rollout/policy_speed_mps"] <= 20.0
    assert 0.0 <= values["rollout/saturated_fraction"] <= 1.0
    assert any(key.startswith("rollout/term_") for key in values)
