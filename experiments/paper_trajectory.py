"""Fig. 6 of :mod:`experiments.paper`: one deterministic evaluation episode of a trained model, in 3D.

:func:`draw_trajectory` evaluates the model on one env seed (recording the episode), draws the 3D and top
views (:func:`experiments.plotting.plot_trajectories_3d`) and the episode's interactive viewer
(:func:`star_ris_uvaa.view.write_episode_html`). The model is either given (``--model``) or the one the
trajectory experiment's trial saved beside its result file; :func:`saved_env_kwargs` finds the scenario it
was trained on.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.algorithms import LABELS, algorithm_class
from experiments.evaluation import eval_seeds, evaluate
from experiments.plotting import plot_trajectories_3d
from experiments.result_store import RESULT
from sb3_hmcd.run_folders import load_args_yaml
from star_ris_uvaa.view import write_episode_html


def saved_env_kwargs(model: Path) -> dict[str, Any]:
    """The scenario a saved model was trained on: the ``spec`` of the trial's ``result.json`` beside it
    (``python -m experiments figure --save-models`` and ``trajectory``), ``<stem>.env_kwargs.json`` or, for an
    rl_zoo3 run folder, the ``env_kwargs`` of ``<run>/StarRisUvaa-v0/args.yml``; else ``{}``."""
    result = model.parent / RESULT
    if model.name == "model.zip" and result.is_file():
        return dict(json.loads(result.read_text())["spec"]["env_kwargs"])
    beside = model.with_suffix(".env_kwargs.json")
    if beside.is_file():
        return dict(json.loads(beside.read_text()))
    args = model.parent / star_ris_uvaa.ENV_ID / "args.yml"
    if args.is_file():
        # rl_zoo3 writes an OrderedDict and reads it back with yaml.UnsafeLoader; this reads it safely
        return dict(load_args_yaml(args).get("env_kwargs") or {})
    return {}


def draw_trajectory(
    model_path: Path, algo: str, overrides: Mapping[str, Any], eval_seed: int | None, folder: Path, name: str
) -> dict[str, Any]:
    """One deterministic evaluation episode of a saved model: ``<folder>/<name>.png`` and ``<name>.html``.

    :param model_path: the model (``.zip``), loaded with the class of ``algo``.
    :param algo: rl_zoo3 name of a learner.
    :param overrides: scenario overrides on top of the one the model was trained on (:func:`saved_env_kwargs`).
    :param eval_seed: env seed of the episode (None: the first evaluation seed).
    :param folder: where the figure, the viewer and the episode file go.
    :param name: stem of the figure and the viewer.
    :return: the episode's metrics and tracks, the flight box, the paths written and a printable ``table``.
    :raises SystemExit: when the scenario does not fit the model's observations.
    """
    env_kwargs = {**saved_env_kwargs(model_path), **overrides}
    model = algorithm_class(algo).load(model_path, device="cpu")
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    if model.observation_space.shape != env.observation_space.shape:
        raise SystemExit(
            f"model {model_path} expects observations {model.observation_space.shape}, the scenario "
            f"{env_kwargs} gives {env.observation_space.shape}: pass its n_uavs=... override"
        )
    seed = eval_seeds(1)[0] if eval_seed is None else eval_seed
    folder.mkdir(parents=True, exist_ok=True)
    episode = evaluate(model, env_kwargs, [seed], record_folder=folder)[0]
    episode_file = episode.pop("episode_file")
    source = f"{LABELS[algo]}, evaluation episode seed {seed} ({model_path})"
    html = write_episode_html(episode_file, folder / f"{name}.html", title=source)
    uavs, users = episode.pop("uav_positions"), episode.pop("user_positions")
    distance = np.linalg.norm(uavs[..., :2] - np.asarray(config.ris_center_m[:2]), axis=-1).mean(axis=1)
    png = plot_trajectories_3d(
        uavs,
        folder / f"{name}.png",
        area_x=config.uav_area_x_m,
        area_y=config.uav_area_y_m,
        altitude=config.uav_altitude_m,
        ris_center=tuple(config.ris_center_m),
        users=users,
        title=f"Fig. 6: {LABELS[algo]} trajectories, evaluation episode seed {seed} ({model_path})",
    )
    table = (
        f"{LABELS[algo]} episode (seed {seed}): reward {episode['episode_reward']:.2f}, sum rate "
        f"{episode['rate_mbps']:.3f} Mbit/s, energy {episode['energy_kj']:.1f} kJ; mean horizontal distance "
        f"to the STAR-RIS {distance[0]:.1f} m at the start, {distance[-1]:.1f} m at the end"
    )
    return {
        "model": str(model_path),
        "algo": algo,
        "env_kwargs": env_kwargs,
        "eval_seed": seed,
        "episode": episode,
        "uav_positions": uavs.tolist(),
        "user_positions": users.tolist(),
        "mean_distance_to_ris_m": distance.tolist(),
        "flight_box": {"x": config.uav_area_x_m, "y": config.uav_area_y_m, "z": config.uav_altitude_m},
        "ris_center_m": list(config.ris_center_m),
        "png": str(png),
        "episode_file": episode_file,
        "html": str(html),
        "table": table,
    }
