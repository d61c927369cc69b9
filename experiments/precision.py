"""How precisely must the swarm fly to keep ``best_scripted``'s gain? (docs/learning.md, issue 29.5)

``best_scripted`` earns about three times the learners' reward with a compact line of UAVs whose axis keeps
every element in phase toward the STAR-RIS and both users (docs/references.md). At 2.4 GHz the wavenumber is
about 50 rad/m, so that phase condition holds only for positions and an axis far more precise than a
stochastic policy's exploration. This study perturbs ``best_scripted`` one way at a time and measures what is
left of its reward:

- ``position``: each slot, every UAV's flown displacement is off by an independent Gaussian error of standard
  deviation ``sigma`` (m) per axis; the policy sees where the UAV went and corrects in the next slot, as a
  closed-loop controller with that much noise would;
- ``axis``: the line's axis is turned by a fixed angle (degrees) about a random direction drawn once per
  episode (90: a compact line with an arbitrary orientation);
- ``excitation``: each slot, every UAV's excitation weight is ``1 - |e|`` with ``e`` Gaussian of standard
  deviation ``sigma``, clipped to ``[0, 1]`` (the spread of a stochastic policy's excitation action);
- ``off_line``: ``k`` of the UAVs (the first ``k``) fly with the ``position`` error of
  :data:`OFF_LINE_SIGMA_M` per slot and axis (off the line: their phases toward the users are random), the
  others precisely: what part of the gain a partly formed line keeps, and so whether one UAV's move onto the
  line pays before the others are there.

:func:`measure` writes ``results/references/precision_<scenario>.json`` (the perturbation, its level, the
per-episode rewards and their mean); :func:`table` is its Markdown table, which the ``precision`` verb
(:mod:`experiments.commands.precision`) prints. Each episode's perturbation is seeded by its env seed, so a
rerun gives the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.evaluation import EVAL_SEED_BASE, HELD_OUT_EVAL_SEED_BASE, eval_seeds, evaluate
from experiments.provenance import git_commit, write_json_atomically
from experiments.references import RESULTS, SCENARIOS
from star_ris_uvaa.config import ScenarioConfig
from star_ris_uvaa.scripted_family import BestScriptedPolicy, FormationMemory

#: The perturbations of the module docstring and the levels they are measured at by default.
DEFAULT_LEVELS: dict[str, tuple[float, ...]] = {
    "position": (0.0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.5),
    "axis": (0.0, 0.1, 0.5, 1.0, 2.0, 5.0, 90.0),
    "excitation": (0.0, 0.1, 0.3),
    "off_line": (0.0, 1.0, 2.0, 4.0, 6.0, 8.0),
}
#: Position error per slot and axis of the UAVs that the ``off_line`` perturbation takes off the line (m): on the
#: plateau of the ``position`` perturbation, where an element's phase toward a user is uniformly random.
OFF_LINE_SIGMA_M = 0.5
PERTURBATIONS = tuple(DEFAULT_LEVELS)


class PerturbedBestScripted(BestScriptedPolicy):
    """``best_scripted`` with one perturbation of the module docstring.

    :param config: the scenario.
    :param perturbation: one of :data:`PERTURBATIONS`.
    :param level: its size: ``sigma`` in m (``position``), the angle in degrees (``axis``) or ``sigma`` of the
        excitation error (``excitation``); 0 is ``best_scripted`` itself.
    :param seed: seed of the perturbation's generator.
    """

    name = "best_scripted_perturbed"

    def __init__(self, config: ScenarioConfig, perturbation: str, level: float, seed: int = 0) -> None:
        if perturbation not in PERTURBATIONS:
            raise ValueError(f"perturbation must be one of {PERTURBATIONS}, got {perturbation!r}")
        problem = level_problem(perturbation, level, config.n_uavs)
        if problem:
            raise ValueError(f"level of {perturbation!r}: {problem}")
        super().__init__(config)
        self.perturbation, self.level = perturbation, float(level)
        self.rng = np.random.default_rng(seed)
        self._turn: np.ndarray | None = None

    def line_axis(self, centre: np.ndarray, users: np.ndarray) -> np.ndarray:
        axis = super().line_axis(centre, users)
        if self.perturbation != "axis" or self.level == 0.0:
            return axis
        if self._turn is None:
            self._turn = self.rng.normal(size=3)
        normal = self._turn - (self._turn @ axis) * axis
        normal /= np.linalg.norm(normal)
        angle = np.deg2rad(self.level)
        return np.cos(angle) * axis + np.sin(angle) * normal  # type: ignore[no-any-return]

    def formation_actions(self, positions: np.ndarray, users: np.ndarray, memory: FormationMemory) -> np.ndarray:
        actions = super().formation_actions(positions, users, memory)
        if self.level == 0.0:
            return actions
        if self.perturbation == "excitation":
            error = np.abs(self.rng.normal(scale=self.level, size=self.n_uavs))
            actions[:, 0] = np.clip(actions[:, 0] - error, 0.0, 1.0)
        elif self.perturbation in ("position", "off_line"):  # the flown displacement off by a Gaussian error
            config, dt = self.config, self.config.slot_s
            # position: every UAV; off_line: the first k (the others keep their actions, bit for bit)
            count = self.n_uavs if self.perturbation == "position" else int(self.level)
            sigma = self.level if self.perturbation == "position" else OFF_LINE_SIGMA_M
            speed, heading, climb = actions[:, 1], actions[:, 2], actions[:, 3]
            moved = dt * np.column_stack([speed * np.cos(heading), speed * np.sin(heading), climb])
            moved = (moved + sigma * self.rng.normal(size=moved.shape))[:count]
            actions[:count, 1] = np.clip(
                np.hypot(moved[:, 0], moved[:, 1]) / dt,
                config.min_horizontal_speed_mps,
                config.max_horizontal_speed_mps,
            )
            actions[:count, 2] = np.arctan2(moved[:, 1], moved[:, 0])
            climb_limit = config.max_vertical_speed_mps
            actions[:count, 3] = np.clip(moved[:, 2] / dt, -climb_limit, climb_limit)
        return actions


def level_problem(perturbation: str, level: float, n_uavs: int) -> str | None:
    """What is wrong with a perturbation's level (``None`` when it is valid)."""
    if not np.isfinite(level) or level < 0.0:
        return f"must be finite and >= 0, got {level}"
    if perturbation == "axis" and level > 90.0:
        return f"an angle must be <= 90 degrees, got {level}"
    if perturbation == "off_line" and (level != int(level) or level > n_uavs):
        return f"a number of UAVs must be a whole number <= n_uavs = {n_uavs}, got {level}"
    return None


def episode_rewards(env_kwargs: dict[str, Any], seeds: Sequence[int], perturbation: str, level: float) -> list[float]:
    """Episode rewards of :class:`PerturbedBestScripted` on the env seeds, its generator seeded by each one."""
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    rewards = []
    for seed in seeds:
        policy = PerturbedBestScripted(config, perturbation, level, seed=seed)
        rewards.append(float(evaluate(policy, env_kwargs, [seed])[0]["episode_reward"]))  # type: ignore[arg-type]
    env.close()
    return rewards


def measure(
    scenario: str, episodes: int, levels: dict[str, Sequence[float]], held_out: bool = False, folder: Path = RESULTS
) -> dict[str, Any]:
    """Every perturbation at each of its levels on the same episodes; written to
    ``folder/precision_<scenario>.json``."""
    env_kwargs = SCENARIOS[scenario]
    seeds = eval_seeds(episodes, HELD_OUT_EVAL_SEED_BASE if held_out else EVAL_SEED_BASE)
    rows = []
    for perturbation, values in levels.items():
        for level in values:
            rewards = episode_rewards(env_kwargs, seeds, perturbation, level)
            rows.append(
                {
                    "perturbation": perturbation,
                    "level": level,
                    "episode_reward": [round(r, 3) for r in rewards],
                    "mean": round(float(np.mean(rewards)), 3),
                }
            )
            print(f"{scenario}: {perturbation} {level:g}: {rows[-1]['mean']:.1f}", flush=True)
    result = {"scenario": scenario, "env_kwargs": env_kwargs, "seeds": seeds, "commit": git_commit(), "rows": rows}
    write_json_atomically(folder / f"precision_{scenario}.json", result)
    return result


UNITS = {"position": "sigma, m", "axis": "degrees", "excitation": "sigma", "off_line": "UAVs off the line"}


def table(result: dict[str, Any]) -> str:
    """Markdown table of a :func:`measure` result: each perturbation's mean reward and its share of the
    unperturbed ``best_scripted``'s."""
    base = next((r["mean"] for r in result["rows"] if r["level"] == 0.0), None)
    lines = ["| perturbation | level | mean episode reward | share of best_scripted |", "|---|---|---|---|"]
    for row in result["rows"]:
        share = f"{row['mean'] / base:.0%}" if base else "-"
        label = f"{row['perturbation']} ({UNITS[row['perturbation']]})"
        lines.append(f"| {label} | {row['level']:g} | {row['mean']:.1f} | {share} |")
    return "\n".join(lines)
