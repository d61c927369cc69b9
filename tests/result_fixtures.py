"""Synthetic result files in the exact layout and format the sweep writes, for the report tests.

:func:`write_experiment` takes the trial specs of a registry experiment (so labels, paths and specs are
those of ``python -m experiments sweep``) and writes one ``result.json`` per trial in
:func:`experiments.trial.run_trial`'s format, with metric values from a ``truth`` function of
``(algo, swept value)`` plus seeded noise.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from experiments.result_store import (
    RESULT,
    SERIES,
    SERIES_FIELDS,
    SERIES_FILE,
    decode_series,
    encode_series,
    read_series,
    write_result,
)
from experiments.sweep_results import result_path
from experiments.sweep_specs import EXPERIMENTS
from experiments.trial import EPISODE_KEYS, resolved_hyperparams, resolved_scenario

#: ``truth(algo, value) -> {"episode_reward": ..., "rate_mbps": ..., "energy_kj": ...}`` (means).
Truth = Callable[[str, "float | None"], Mapping[str, float]]


#: Periodic evaluations per run in the synthetic ``curve``.
CURVE_POINTS = 10


def evaluation_curve(spec: Any, final: float, rng: np.random.Generator, rising: bool) -> list[dict[str, float]]:
    """The periodic evaluations: a curve that has flattened at ``final`` over the last half of the run, or,
    with ``rising``, one that climbs linearly to it; each run offset by 2 % of ``final`` (the seed-to-seed
    spread) plus 0.2 % noise per evaluation."""
    steps = np.linspace(spec.timesteps / CURVE_POINTS, spec.timesteps, CURVE_POINTS)
    shape = steps / spec.timesteps if rising else np.minimum(1.0, 2.0 * steps / spec.timesteps)
    offset = 0.02 * abs(final) * rng.standard_normal()
    values = final * shape + offset + 0.002 * abs(final) * rng.standard_normal(CURVE_POINTS)
    return [{"timesteps": float(t), "episode_reward": float(v)} for t, v in zip(steps, values)]


def result_file(
    spec: Any,
    truth: Mapping[str, float],
    rng: np.random.Generator,
    noise: float | Mapping[str, float],
    rising: bool = False,
) -> dict[str, Any]:
    """One synthetic result: ``episodes`` around ``truth`` (relative noise, per metric where a mapping; 0
    gives exact values), a training history rising linearly to the final reward, and an evaluation curve
    (:func:`evaluation_curve`) for a trained spec."""
    spread = noise if isinstance(noise, Mapping) else dict.fromkeys(truth, noise)
    episodes = []
    for index in range(spec.eval_episodes):
        row = {
            "seed": spec.eval_seed_start + index,
            "qos_rate": 0.8,
            "rate_k_mbps": 1.0,
            "rate_j_mbps": 0.5,
            "out_of_bounds": 0.0,
            "collisions": 0.0,
        }
        for key, value in truth.items():
            row[key] = float(value * (1.0 + spread.get(key, 0.0) * rng.standard_normal()))
        episodes.append({key: row[key] for key in ("seed", *EPISODE_KEYS) if key in row})
    n_history = max(spec.timesteps // spec.horizon, 1)
    final = truth["episode_reward"]
    history = [
        {
            "timesteps": float((i + 1) * spec.horizon),
            "episode_reward": float(final * (i + 1) / n_history + 0.02 * abs(final) * rng.standard_normal()),
            "rate_mbps": 1.0,
            "energy_kj": 1.0,
        }
        for i in range(n_history)
    ]
    # Two UAVs flying 10 slots from the box's middle toward the STAR-RIS side, users standing still.
    path = np.linspace([1500.0, 1400.0, 75.0], [1500.0, 1449.0, 61.0], 11)
    uavs = np.stack([path, path + np.array([10.0, 0.0, 0.0])], axis=1)
    users = np.tile([[1505.0, 1445.0], [1505.0, 1555.0]], (11, 1, 1))
    return {
        "spec": asdict(spec),
        "label": spec.label,
        "scenario": resolved_scenario(spec.env_kwargs),
        "hyperparams": resolved_hyperparams(spec),
        "episodes": episodes,
        "summary": {key: float(np.mean([e[key] for e in episodes])) for key in EPISODE_KEYS},
        "curve": evaluation_curve(spec, final, rng, rising) if spec.timesteps else [],
        "tracks": {"seed": 100_000, "uav_positions": uavs.tolist(), "user_positions": users.tolist()},
        "history": history,
        "train_seconds": 12.5,
        "total_seconds": 13.0,
        "commit": "0123456789abcdef",
        "env_id": "StarRisUvaa-v0",
        "checkpoint_every": 0,
        "resumed_at": [],
    }


def as_stored(result: Mapping[str, Any]) -> dict[str, Any]:
    """``result`` as its files give it back: its series at their stored precision."""
    series = {key: result[key] for key in SERIES_FIELDS if key in result}
    return {**result, **decode_series(encode_series(series))}


def whole_result(path: Path) -> dict[str, Any]:
    """A result file with its sidecar's ``history`` and ``tracks`` put back, unchecked (to damage it)."""
    record = json.loads(path.read_text())
    series = read_series(path, record)
    return {key: value for key, value in record.items() if key != SERIES_FILE} | series


def edit(path: Path, change: Callable[[dict[str, Any]], None]) -> None:
    """Change a result file in memory (its sidecar's fields included) and write it back in today's format:
    a damaged history or track lands in the sidecar, recorded with its new SHA-256."""
    data = whole_result(path)
    change(data)
    write_result(path, data)


def copy_result(source: Path, target: Path, move: bool = False) -> None:
    """Copy (or move) a result file and its sidecar to the folder of ``target`` (a ``result.json``)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    for name in (RESULT, SERIES):
        (shutil.move if move else shutil.copy)(source.parent / name, target.parent / name)


def write_experiment(
    root: Path,
    name: str,
    truth: Truth,
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    timesteps: int = 1000,
    eval_episodes: int = 4,
    noise: float | Mapping[str, float] = 0.02,
    rising: Sequence[str] = (),
    **spec_kwargs: Any,
) -> list[Path]:
    """Write the result files of experiment ``name`` under ``root``; return their paths.

    :param rising: labels whose evaluation curves still climb at the end (they fail the convergence gate).
    """
    experiment = EXPERIMENTS[name]
    rng = np.random.default_rng(len(name))
    paths = []
    for spec in experiment.specs(seeds, timesteps, eval_episodes=eval_episodes, **spec_kwargs):
        path = result_path(root, name, spec)
        values = truth(spec.algo, experiment.value_of(spec))
        write_result(path, result_file(spec, values, rng, noise, rising=spec.label in rising))
        paths.append(path)
    return paths
