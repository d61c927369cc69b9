"""Learning checks (slow): after a small budget HMCD beats the scripted references and the random baseline."""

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


REDUCED = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}


@pytest.mark.slow
def test_hmcd_beats_the_scripted_references_and_random_on_a_reduced_star_ris_scenario() -> None:
    """After 4,000 slots HMCD's deterministic policy earns more than flying to the STAR-RIS and holding there
    (``toward_ris``, the best scripted reference; mean over three seeds), and more than hovering at full
    excitation and than Random on every seed, on the same evaluation episodes. HMCD clamps its targets as
    ``zoo_configs/hmcd.yml`` does (``clip_target_q``). (Measured when this test was last changed, on the
    default geofence and separation hold: HMCD 71.2, 68.3, 64.5 for seeds 0, 1, 2, the same with and without
    the clamp, since no target leaves the range of returns in 4,000 slots here; toward_ris 54.7, hover 25.0.)"""
    star_ris_uvaa = pytest.importorskip("star_ris_uvaa")
    from star_ris_uvaa.scripted import make_scripted_policy

    def make_env() -> gym.Env:
        return gym.make(star_ris_uvaa.ENV_ID, **REDUCED)

    trained, random = [], []
    for seed in SEEDS:
        model = HMCD(
            "MlpPolicy",
            make_env(),
            seed=seed,
            learning_starts=200,
            batch_size=64,
            policy_kwargs={"net_arch": [64, 64]},
            clip_target_q=True,
        )
        model.learn(4_000)
        trained.append(evaluate(model, make_env, 0))
        random.append(evaluate(RandomAgent("MlpPolicy", make_env(), seed=seed), make_env, 0))
    references = {}
    for name in ("hover", "toward_ris"):
        references[name] = evaluate(make_scripted_policy(name, make_env()), make_env, 0)  # type: ignore[arg-type]
    assert sum(trained) / len(trained) > references["toward_ris"], f"HMCD {trained} vs {references}"
    assert all(t > references["hover"] for t in trained), f"HMCD {trained} vs {references}"
    assert all(t > r for t, r in zip(trained, random)), f"HMCD {trained} vs Random {random}"


@pytest.mark.slow
def test_hmcd_learns_on_the_toy_env() -> None:
    check_learning(lambda: ToyUavEnv(n_uavs=2, horizon=20), budget=2_000)
