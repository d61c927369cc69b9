"""Evaluation shared by the main job, the paper figures and the sweep trials.

- :func:`evaluate` runs deterministic (or stochastic) episodes of a policy on given env seeds and returns
  per episode the reward, the domain metrics and the UAV / user tracks;
- :func:`summarise` / :func:`pooled_summary` give the mean and standard deviation of the table columns
  (:data:`COLUMNS`), :func:`format_table` prints them, one row per policy;
- :func:`paired_difference` compares two policies episode by episode (paired by env seed).

Every evaluation uses the env seeds :func:`eval_seeds` (from :data:`EVAL_SEED_BASE` on), shared by all
policies and disjoint from the training and ``EvalCallback`` seeds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

import star_ris_uvaa
from sb3_hmcd.callbacks import EpisodeMetrics
from star_ris_uvaa.episode import EpisodeRecorder

#: Env seeds of the final comparison (shared by every policy; disjoint from training and EvalCallback seeds):
#: the tuning episodes, on which defaults are chosen ...
EVAL_SEED_BASE = 100_000
#: ... and the first env seed of the held-out episodes, on which results are reported (docs/statistics.md).
HELD_OUT_EVAL_SEED_BASE = 200_000


def eval_seeds(n_episodes: int, start: int = EVAL_SEED_BASE) -> list[int]:
    """The env seeds of every evaluation (shared by all policies; disjoint from training seeds), from
    ``start`` on (:data:`EVAL_SEED_BASE`: the tuning episodes; :data:`HELD_OUT_EVAL_SEED_BASE`: held out)."""
    return [start + i for i in range(n_episodes)]


def evaluate(
    model: BaseAlgorithm,
    env_kwargs: dict[str, Any],
    seeds: Sequence[int],
    deterministic: bool = True,
    record_folder: Path | None = None,
) -> list[dict[str, Any]]:
    """Run one episode per seed; per episode: reward, the domain metrics, and the UAV / user tracks.

    :param record_folder: if given, every episode is also saved there as ``episode_seed<seed>.npz``
        (:mod:`star_ris_uvaa.episode`; ``python -m star_ris_uvaa.view`` draws it) and its path is the
        episode's ``episode_file``.
    """
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    recorder = EpisodeRecorder(env.unwrapped.config, policy=type(model).__name__, deterministic=deterministic)  # type: ignore[attr-defined]
    episodes = []
    for seed in seeds:
        observation, info = env.reset(seed=seed)
        recorder.reset(info)
        metrics, reward_sum = EpisodeMetrics(), 0.0
        uavs, users = [info["uav_positions"]], [info["user_positions"]]
        done = False
        while not done:
            action, _ = model.predict(observation, deterministic=deterministic)
            observation, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            reward_sum += float(reward)
            metrics.add(info)
            recorder.step(info, env.unwrapped.to_physical(action)[:, 0])  # type: ignore[attr-defined]
            uavs.append(info["uav_positions"])
            users.append(info["user_positions"])
        episode = {
            "seed": seed,
            "episode_reward": reward_sum,
            **metrics.summary(),
            "uav_positions": np.stack(uavs),
            "user_positions": np.stack(users),
        }
        if record_folder is not None:
            episode["episode_file"] = str(recorder.save(Path(record_folder) / f"episode_seed{seed}.npz", seed=seed))
        episodes.append(episode)
    env.close()
    return episodes


COLUMNS = [
    ("rate_mbps", "sum rate Mbit/s"),
    ("rate_k_mbps", "K Mbit/s"),
    ("rate_j_mbps", "J Mbit/s"),
    ("energy_kj", "energy kJ/episode"),
    ("qos_rate", "QoS met"),
    ("episode_reward", "reward"),
]


def summarise(episodes: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Mean and standard deviation of each table column over the episodes."""
    return {
        key: {"mean": float(np.mean([e[key] for e in episodes])), "std": float(np.std([e[key] for e in episodes]))}
        for key, _ in COLUMNS
    }


def pooled_summary(episodes_per_seed: Sequence[list[dict[str, Any]]]) -> dict[str, dict[str, float]]:
    """:func:`summarise` over the evaluation episodes of every seed together."""
    return summarise([episode for episodes in episodes_per_seed for episode in episodes])


def format_table(summaries: dict[str, dict[str, dict[str, float]]], n_episodes: int) -> str:
    """A fixed-width table: one row per policy, mean +- std over ``n_episodes`` episodes."""
    header = f"{'policy':<12}" + "".join(f"{label:>20}" for _, label in COLUMNS)
    lines = [f"evaluation on {n_episodes} episodes, same env seeds for every policy (mean +- std)", header]
    for name, summary in summaries.items():
        cells = "".join(f"{summary[key]['mean']:>11.3f} +- {summary[key]['std']:<5.2f}" for key, _ in COLUMNS)
        lines.append(f"{name:<12}{cells}")
    return "\n".join(lines)


def paired_difference(
    first: Sequence[dict[str, Any]], second: Sequence[dict[str, Any]], key: str = "episode_reward"
) -> dict[str, float]:
    """Mean of ``first - second`` over episodes paired by env seed, with a 95% percentile bootstrap CI.

    :param first: evaluation episodes of one policy (:func:`evaluate`).
    :param second: the other policy's episodes on the same seeds.
    :param key: the compared column.
    :return: ``mean``, ``low``, ``high``.
    """
    from scipy.stats import bootstrap

    by_seed = {episode["seed"]: episode[key] for episode in second}
    differences = np.array([episode[key] - by_seed[episode["seed"]] for episode in first], dtype=float)
    if differences.size < 2:
        return {"mean": float(differences.mean()), "low": math.nan, "high": math.nan}
    interval = bootstrap((differences,), np.mean, n_resamples=10_000, method="percentile", random_state=0)
    low, high = interval.confidence_interval
    return {"mean": float(differences.mean()), "low": float(low), "high": float(high)}
