"""Building blocks of :mod:`experiments.paper`: one training run, seed aggregation (the zoo hyperparameters
are :mod:`experiments.zoo_config`'s).

- :func:`train_run` builds the algorithm on a monitored ``StarRisUvaa-v0`` and runs
  ``model.learn(..., callback=DomainMetricsCallback())`` in-process (SB3's own loop).
- :func:`evaluate_run` evaluates it deterministically with :func:`experiments.evaluation.evaluate` on
  shared env seeds; :func:`reward_curves` stacks the per-episode training rewards of several seeds.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm

from experiments.algorithms import algorithm_class
from experiments.evaluation import evaluate
from experiments.plotting import moving_average
from experiments.zoo_config import make_env, zoo_hyperparams
from sb3_hmcd.callbacks import DomainMetricsCallback


@dataclass
class Run:
    """One training run (or, for Random, one untrained policy).

    :ivar algo: rl_zoo3 name.
    :ivar seed: training seed (SB3's ``seed``: networks, exploration, training env).
    :ivar model: the algorithm.
    :ivar history: one row per training episode (:class:`~sb3_hmcd.callbacks.DomainMetricsCallback`).
    :ivar train_seconds: wall time of ``learn`` (s).
    :ivar timesteps: training slots.
    :ivar hyperparams: plain config values used (for the report).
    """

    algo: str
    seed: int
    model: BaseAlgorithm
    history: list[dict[str, float]] = field(default_factory=list)
    train_seconds: float = 0.0
    timesteps: int = 0
    hyperparams: dict[str, Any] = field(default_factory=dict)

    @property
    def env_config(self) -> Any:
        """The :class:`~star_ris_uvaa.ScenarioConfig` of the env the model was built on (read back)."""
        env = self.model.get_env()
        assert env is not None
        return env.get_attr("config")[0]


def train_run(
    algo: str,
    env_kwargs: Mapping[str, Any],
    timesteps: int,
    seed: int,
    overrides: Mapping[str, Any] | None = None,
) -> Run:
    """Build ``algo`` from its zoo config and train it for ``timesteps`` slots (Random: built, not trained).

    :param algo: rl_zoo3 name.
    :param env_kwargs: :class:`~star_ris_uvaa.ScenarioConfig` overrides.
    :param timesteps: training budget (slots); ignored for ``random``.
    :param seed: SB3 seed.
    :param overrides: hyperparameter overrides (``-params``).
    :return: the :class:`Run`.
    """
    policy, kwargs, raw = zoo_hyperparams(algo, overrides)
    cls = algorithm_class(algo)
    model = cls(policy, make_env(env_kwargs), seed=seed, device="cpu", verbose=0, **kwargs)
    run = Run(algo, seed, model, hyperparams=raw)
    if algo == "random":
        return run
    callback = DomainMetricsCallback(keep_history=True)
    start = time.perf_counter()
    model.learn(int(timesteps), callback=callback)
    run.train_seconds = time.perf_counter() - start
    run.history, run.timesteps = callback.history, int(timesteps)
    return run


def evaluate_run(run: Run, env_kwargs: Mapping[str, Any], seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Deterministic evaluation episodes of ``run.model`` on ``seeds`` (:func:`experiments.evaluation.evaluate`)."""
    return evaluate(run.model, dict(env_kwargs), seeds, deterministic=True)


def reward_curves(histories: Sequence[Sequence[Mapping[str, float]]], window: int) -> dict[str, Any]:
    """Per-episode training rewards of several seeds, smoothed, with the mean and std over seeds.

    :param histories: :attr:`Run.history` of the runs of one configuration, one per seed (same budget
        and horizon; the curves are cut to the shortest).
    :param window: episodes of the trailing moving average (1: no smoothing).
    :return: ``episodes`` (1-based), ``timesteps``, ``reward_per_seed`` (raw, ``(seeds, E)``),
        ``smoothed_per_seed``, ``reward_mean``, ``reward_std`` (of the smoothed curves over seeds),
        and the same mean / std for the sum rate (``rate_mbps_*``) and energy (``energy_kj_*``), as lists.
    """
    n_episodes = min(len(history) for history in histories)
    if n_episodes == 0:
        raise ValueError("no training episode finished: raise --timesteps above the horizon")

    def column(key: str) -> np.ndarray:
        return np.array([[row[key] for row in history[:n_episodes]] for history in histories], dtype=float)

    rewards = column("episode_reward")
    smoothed = moving_average(rewards, window)
    curves: dict[str, Any] = {
        "episodes": list(range(1, n_episodes + 1)),
        "timesteps": column("timesteps")[0].tolist(),
        "reward_per_seed": rewards.tolist(),
        "smoothed_per_seed": smoothed.tolist(),
        "reward_mean": smoothed.mean(axis=0).tolist(),
        "reward_std": smoothed.std(axis=0).tolist(),
    }
    for key in ("rate_mbps", "energy_kj"):
        values = moving_average(column(key), window)
        curves[f"{key}_mean"], curves[f"{key}_std"] = values.mean(axis=0).tolist(), values.std(axis=0).tolist()
    return curves
