"""The reward landscape of holding a formation: where in the flight box is it worth going?

A learner that has not reached the best place of the box has either not found it or found it too risky;
this probe tells which place is best without any learning. For each anchor ``(y, z)`` on a grid (``x``
fixed), the scripted :class:`~star_ris_uvaa.scripted.TowardRisPolicy` flies its line formation to that
anchor (at ``v_me``, exactly, never leaving the box) and holds it; the table is the mean deterministic
episode reward (eq. 21) and sum rate over the shared evaluation seeds ``100000 ..`` (:func:`landscape`);
:func:`end_positions` gives where each configuration of an experiment's result files ended: the mean
``(y, z)`` of its UAVs over the last :data:`LAST_SLOTS` slots of the recorded evaluation episode, averaged
over seeds. The command line is the ``landscape`` verb (:mod:`experiments.commands.landscape`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.evaluation import eval_seeds, evaluate
from experiments.plotting import plot_landscape
from experiments.result_store import RESULT, read_series
from star_ris_uvaa.scripted import TowardRisPolicy

DEFAULT_Y = (1400.0, 1415.0, 1430.0, 1440.0, 1449.0)
DEFAULT_Z = (61.0, 65.0, 70.0, 75.0, 80.0)
#: Slots at the end of an episode over which a swarm's resting place is averaged.
LAST_SLOTS = 20


def landscape(
    ys: Sequence[float],
    zs: Sequence[float],
    x: float = 1500.0,
    episodes: int = 10,
    env_kwargs: dict[str, Any] | None = None,
    hold: str = "hover",
) -> list[dict[str, float]]:
    """One row per anchor ``(x, y, z)`` (m): mean episode reward, sum rate (Mbit/s), energy (kJ), and
    out-of-bounds / collision counts over ``episodes`` evaluation episodes of the held formation.

    :param ys: anchor ``y`` values (m). :param zs: anchor altitudes (m). :param x: anchor ``x`` (m).
    :param episodes: evaluation episodes per anchor (env seeds ``100000 ..``).
    :param env_kwargs: :class:`star_ris_uvaa.ScenarioConfig` overrides.
    :param hold: how the formation holds once arrived (``TowardRisPolicy``'s ``hold``).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env_kwargs = dict(env_kwargs or {})
    config = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs).unwrapped.config  # type: ignore[attr-defined]
    seeds = eval_seeds(episodes)
    rows = []
    for y in ys:
        for z in zs:
            policy = TowardRisPolicy(config, anchor_m=(x, y, z), hold=hold)
            results = evaluate(policy, env_kwargs, seeds)  # type: ignore[arg-type]
            row = {"x_m": float(policy.slots[:, 0].mean()), "y_m": float(policy.slots[0, 1])}
            row["z_m"] = float(policy.slots[0, 2])
            for key in ("episode_reward", "rate_mbps", "energy_kj", "out_of_bounds", "collisions"):
                row[key] = float(np.mean([episode[key] for episode in results]))
            rows.append(row)
    return rows


def lone_uav(
    lone_yz: tuple[float, float],
    rest_yz: tuple[float, float],
    x: float = 1500.0,
    episodes: int = 10,
    settle_slots: int = 50,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, float]:
    """What one UAV earns by going alone: the formation's first slot (smallest ``x``) at ``lone_yz``, the
    others at ``rest_yz`` (m). Means per slot over the slots after ``settle_slots`` (all UAVs arrived) of
    the lone UAV's own reward (eq. 21), of the team reward (mean over UAVs) and of the sum rate (Mbit/s)."""
    env = gym.make(star_ris_uvaa.ENV_ID, **dict(env_kwargs or {}))
    policy = TowardRisPolicy(env.unwrapped.config, anchor_m=(x, *rest_yz))  # type: ignore[attr-defined]
    policy.slots[0, 1:] = TowardRisPolicy(env.unwrapped.config, anchor_m=(x, *lone_yz)).slots[0, 1:]  # type: ignore[attr-defined]
    own, team, rate = [], [], []
    for seed in eval_seeds(episodes):
        observation, _ = env.reset(seed=seed)
        truncated, slot = False, 0
        while not truncated:
            action, _ = policy.predict(observation)
            observation, reward, _, truncated, info = env.step(action)
            slot += 1
            if slot > settle_slots:
                lone = int(np.argmin(info["uav_positions"][:, 0]))  # slots are taken in x order
                own.append(info["agent_rewards"][lone])
                team.append(float(reward))
                rate.append(info["rate_bps"] / 1e6)
    env.close()
    return {"lone_reward": float(np.mean(own)), "team_reward": float(np.mean(team)), "rate_mbps": float(np.mean(rate))}


def end_positions(results: Path) -> dict[str, tuple[float, float]]:
    """Label -> mean ``(y, z)`` (m) of the UAVs over the last :data:`LAST_SLOTS` slots of each trial's recorded
    evaluation episode (``tracks`` of its ``result.json``'s sidecar, :func:`~experiments.result_store.read_series`),
    averaged over the label's seeds."""
    found: dict[str, list[np.ndarray]] = {}
    for path in sorted(results.glob(f"*/seed_*/{RESULT}")):
        tracks = read_series(path, json.loads(path.read_text())).get("tracks") or {}
        if "uav_positions" in tracks:
            last = np.asarray(tracks["uav_positions"], dtype=float)[-LAST_SLOTS:]
            found.setdefault(path.parent.parent.name, []).append(last[..., 1:].reshape(-1, 2).mean(axis=0))
    return {label: tuple(float(v) for v in np.mean(ends, axis=0)) for label, ends in found.items()}  # type: ignore[misc]


def format_grid(rows: Sequence[dict[str, float]], key: str = "episode_reward") -> str:
    """A ``y`` x ``z`` table of ``key`` (rows: ``y``; columns: ``z``)."""
    ys = sorted({row["y_m"] for row in rows})
    zs = sorted({row["z_m"] for row in rows})
    cell = {(row["y_m"], row["z_m"]): row[key] for row in rows}
    lines = [
        f"{key} of a line formation held at (y, z); y down, z across",
        "y \\ z m | " + " | ".join(f"{z:g}" for z in zs),
    ]
    lines += [f"{y:g} | " + " | ".join(f"{cell[(y, z)]:.1f}" for z in zs) for y in ys]
    return "\n".join(lines)


def draw_landscape(rows: Sequence[dict[str, float]], figure: Path, ends: dict[str, tuple[float, float]]) -> Path:
    """The ``y`` x ``z`` grid of the rows' episode reward as ``figure`` (a PNG), with the end positions ``ends``
    (:func:`end_positions`) marked; return its path."""
    ys, zs = sorted({r["y_m"] for r in rows}), sorted({r["z_m"] for r in rows})
    grid = np.array(
        [[next(r["episode_reward"] for r in rows if (r["y_m"], r["z_m"]) == (y, z)) for z in zs] for y in ys]
    )
    return plot_landscape(ys, zs, grid, figure, ends)
