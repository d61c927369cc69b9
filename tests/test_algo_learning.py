"""Learning checks (slow): after a small budget HMCD beats its initial policy and the random baseline."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from toy_env import ToyUavEnv, single_thread

from sb3_hmcd import HMCD, RandomAgent

_single_thread = pytest.fixture(autouse=True)(single_thread)

SEEDS = (0, 1, 2)
EVAL_EPISODES = 10


def evaluate(model: HMCD | RandomAgent, make_env: Callable[[], gym.Env], seed: int) -> float:
    env = Monitor(make_env())
    env.reset(seed=100 + seed)
    mean_return, _ = evaluate_policy(model, env, n_eval_episodes=EVAL_EPISODES, deterministic=True)
    return float(mean_return)


def check_learning(make_env: Callable[[], gym.Env], budget: int) -> None:
    results = []
    for seed in SEEDS:
        model = HMCD(
            "MlpPolicy", make_env(), seed=seed, learning_starts=200, batch_size=64, policy_kwargs={"net_arch": [64, 64]}
        )
        initial = evaluate(model, make_env, seed)
        model.learn(budget)
        trained = evaluate(model, make_env, seed)
        random = evaluate(RandomAgent("MlpPolicy", make_env(), seed=seed), make_env, seed)
        results.append((seed, initial, trained, random))
    for seed, initial, trained, random in results:
        assert trained > initial and trained > random, f"seed {seed}: {results}"


@pytest.mark.slow
def test_hmcd_learns_on_a_reduced_star_ris_scenario() -> None:
    pytest.importorskip("star_ris_uvaa")
    # About 35 s per seed on 2 cores; at 2000 steps HMCD is still level with the random baseline.
    check_learning(lambda: gym.make("StarRisUvaa-v0", n_uavs=2, ris_rows=2, ris_cols=3, horizon=20), budget=4_000)


@pytest.mark.slow
def test_hmcd_learns_on_the_toy_env() -> None:
    check_learning(lambda: ToyUavEnv(n_uavs=2, horizon=20), budget=2_000)
