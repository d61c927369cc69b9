"""Run one episode of the default scenario with random UAV actions and the ATSO STAR-RIS agent.

:func:`run_episode` runs it (and can save it, :mod:`star_ris_uvaa.episode`); its command line is the
``episode`` verb (:mod:`experiments.commands.episode`, ``make episode``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from star_ris_uvaa.episode import EpisodeRecorder


def run_episode(seed: int = 0, *, save: str | Path | None = None, **config: Any) -> dict[str, Any]:
    """One episode with uniform random joint actions; returns the per-slot means, the episode's team reward
    (``episode_reward``, the sum over its slots) and, with ``save``, the path of the saved episode as
    ``episode_file``."""
    env = gym.make(star_ris_uvaa.ENV_ID, **config)
    recorder = EpisodeRecorder(env.unwrapped.config, label="random UAV actions", seed=seed)  # type: ignore[attr-defined]
    env.action_space.seed(seed)
    _, info = env.reset(seed=seed)
    recorder.reset(info)
    totals: dict[str, list[float]] = {"rate": [], "rate_k": [], "rate_j": [], "energy": [], "reward": []}
    terms: dict[str, list[float]] = {}
    truncated = False
    while not truncated:
        action = env.action_space.sample()
        _, reward, _, truncated, info = env.step(action)
        recorder.step(info, env.unwrapped.to_physical(action)[:, 0])  # type: ignore[attr-defined]
        totals["rate"].append(info["rate_bps"])
        totals["rate_k"].append(info["rate_k_bps"])
        totals["rate_j"].append(info["rate_j_bps"])
        totals["energy"].append(float(np.mean(info["energy_j"])))
        totals["reward"].append(float(reward))
        for name, values in info["reward_terms"].items():
            terms.setdefault(name, []).append(float(np.mean(values)))
    env.close()
    summary: dict[str, Any] = {name: float(np.mean(values)) for name, values in totals.items()}
    summary["slots"] = len(totals["rate"])
    summary["episode_reward"] = float(np.sum(totals["reward"]))
    summary["terms"] = {name: float(np.mean(values)) for name, values in terms.items()}
    if save is not None:
        summary["episode_file"] = recorder.save(save)
    return summary
