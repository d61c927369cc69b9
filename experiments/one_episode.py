"""Run one episode of the default scenario with random UAV actions and the ATSO STAR-RIS agent.

Usage: ``python -m experiments.one_episode [--seed 0] [--save EPISODE.npz] [--html EPISODE.html] [key=value ...]``
where each ``key=value`` overrides a :class:`star_ris_uvaa.ScenarioConfig` field (e.g.
``ris_controller=cophase``). ``--save`` writes the episode (:mod:`star_ris_uvaa.episode`), ``--html`` its
interactive viewer (:mod:`star_ris_uvaa.view`; the episode file goes beside it).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.cli import parse_overrides, plain_text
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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", type=Path, help="write the episode to this .npz file")
    parser.add_argument("--html", type=Path, help="write the episode's interactive 3D viewer to this .html file")
    parser.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    args = parser.parse_args(argv)
    save = args.save or (args.html.with_suffix(".npz") if args.html else None)
    summary = run_episode(args.seed, save=save, **parse_overrides(args.overrides))
    print(f"one episode of {summary['slots']} slots, random UAV actions, seed {args.seed}")
    print(
        f"  mean sum rate      {summary['rate'] / 1e6:8.3f} Mbit/s "
        f"(K {summary['rate_k'] / 1e6:.3f}, J {summary['rate_j'] / 1e6:.3f})"
    )
    print(f"  mean UAV energy    {summary['energy']:8.1f} J per UAV per slot")
    print(f"  team reward        {summary['episode_reward']:8.1f} per episode (the sum over its slots)")
    print(f"  per slot           {summary['reward']:8.3f}, of which:")
    for name, value in summary["terms"].items():
        print(f"    {name:<22} {value:8.3f}")
    if save is not None:
        print(f"episode: {summary['episode_file']}")
    if args.html is not None:
        from star_ris_uvaa.view import write_episode_html

        page = write_episode_html(summary["episode_file"], args.html, title=f"random UAV actions, seed {args.seed}")
        print(f"viewer:  {page}")


if __name__ == "__main__":
    main()
