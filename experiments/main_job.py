"""The project's main job (``make train``): train HMCD, compare it with RandomAgent, draw two figures.

1. Trains HMCD on the default scenario (8 UAVs, 60-element STAR-RIS, ATSO, 100-slot episodes) through
   the rl-zoo path, ``python -m sb3_hmcd.train --algo hmcd --conf-file zoo_configs/hmcd.yml`` with the
   paper's hyperparameters and a CPU-sized budget (``--timesteps``; the paper's is 300,000), a
   progress bar, periodic ``EvalCallback`` evaluations and TensorBoard logs.
2. Evaluates the trained policy (deterministic), RandomAgent and the scripted references ``hover``,
   ``toward_ris`` and ``best_scripted`` (:mod:`star_ris_uvaa.scripted`) on the same env seeds.
3. Prints a table (sum rate, energy, reward), the difference of HMCD's episode reward to each other policy
   with a 95% bootstrap CI paired by evaluation episode (the CI covers this one trained model's evaluation
   episodes, not another training run: a claim about HMCD needs several training seeds, see
   ``python -m experiments sweep``), writes ``results.json``, a learning-curve PNG and
   a top-view trajectory PNG, and prints where everything went.

:func:`run_main_job` does it all; its command line is the ``train`` verb (:mod:`experiments.commands.train`).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.evaluation import eval_seeds, evaluate, format_table, paired_difference, summarise
from experiments.plotting import plot_learning_curve, plot_trajectories
from sb3_hmcd import HMCD, RandomAgent
from sb3_hmcd import train as zoo_train
from star_ris_uvaa.scripted import make_scripted_policy

#: The env id (and so the zoo-config section) each preset trains on.
PRESET_ENV_IDS = {"default": star_ris_uvaa.ENV_ID, "paper": star_ris_uvaa.PAPER_ENV_ID}
#: Training budget of ``make train`` (slots); sized for about 10 minutes on 2 CPU cores (see docs/training.md).
DEFAULT_TIMESTEPS = 20_000
CONFIG = zoo_train.CONFIG_DIR / "hmcd.yml"


def train_hmcd(
    out: Path,
    timesteps: int,
    seed: int,
    env_kwargs: dict[str, Any],
    threads: int,
    track: bool = False,
    env_id: str = star_ris_uvaa.ENV_ID,
) -> tuple[Path, float]:
    """Train through :func:`sb3_hmcd.train.main` (rl_zoo3's loop) on ``env_id`` (its zoo-config section);
    return the run folder and the wall time (s)."""
    args = [
        "--algo",
        "hmcd",
        "--env",
        env_id,
        "--conf-file",
        str(CONFIG),
        "-n",
        str(timesteps),
        "--seed",
        str(seed),
        "-f",
        str(out / "logs"),
        "-tb",
        str(out / "tensorboard"),
        "-P",
        "--verbose",
        "0",
        "--eval-freq",
        str(max(timesteps // 5, 1)),
        "--eval-episodes",
        "2",
        "--num-threads",
        str(threads),
    ]
    if env_kwargs:
        args += ["--env-kwargs", *(f"{key}:{value!r}" for key, value in env_kwargs.items())]
    if track:
        args.append("--track")
    start = time.perf_counter()
    zoo_train.main(args)
    elapsed = time.perf_counter() - start
    runs = sorted((out / "logs" / "hmcd").glob(f"{env_id}_*"), key=lambda p: int(p.name.split("_")[-1]))
    return runs[-1], elapsed


def read_episodes(path: Path) -> dict[str, list[float]]:
    """Columns of a run's ``episodes.csv`` (written by :class:`~sb3_hmcd.callbacks.DomainMetricsCallback`)."""
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {key: [float(row[key]) for row in rows] for key in (rows[0] if rows else {})}


def run_main_job(
    out: Path,
    *,
    timesteps: int = DEFAULT_TIMESTEPS,
    eval_episodes: int = 10,
    seed: int = 0,
    threads: int = 1,
    track: bool = False,
    preset: str = "default",
    overrides: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Train HMCD, evaluate it beside RandomAgent and the scripted references, draw the two figures.

    :param out: the job's folder (run, figures, ``results.json``).
    :param timesteps: training budget (slots).
    :param eval_episodes: evaluation episodes of every policy (the shared evaluation seeds).
    :param seed: training seed (and RandomAgent's).
    :param threads: torch threads (see docs/training.md).
    :param track: also track the run in wandb.
    :param preset: a key of :data:`PRESET_ENV_IDS` (``paper``: the paper's modelling and learner choices).
    :param overrides: :class:`star_ris_uvaa.ScenarioConfig` overrides, over the preset's scenario.
    :return: what ``results.json`` holds: the settings, the run folder, the evaluation seeds, each policy's
        summary and HMCD's paired differences to the others.
    """
    env_id = PRESET_ENV_IDS[preset]
    env_kwargs = {**star_ris_uvaa.preset_scenario(preset), **(overrides or {})}

    print(
        f"== main job: HMCD on {env_id} {env_kwargs or '(default scenario)'}, "
        f"{timesteps} training slots (paper: 300000), seed {seed} =="
    )
    run, train_seconds = train_hmcd(out, timesteps, seed, env_kwargs, threads, track, env_id)
    print(f"trained in {train_seconds:.0f} s ({timesteps / train_seconds:.1f} slots/s); run folder {run}")

    seeds = eval_seeds(eval_episodes)
    hmcd = HMCD.load(run / f"{env_id}.zip", device="cpu")
    policies = _policies(hmcd, gym.make(star_ris_uvaa.ENV_ID, **env_kwargs), seed)
    results = {name: evaluate(policy, env_kwargs, seeds) for name, policy in policies.items()}
    summaries = {name: summarise(episodes) for name, episodes in results.items()}
    print(format_table(summaries, len(seeds)))
    differences = _hmcd_differences(results, len(seeds))
    curve_path, trajectory_path = _figures(run, out, env_kwargs, results, summaries, timesteps, seed, seeds)
    report = {
        "timesteps": timesteps,
        "seed": seed,
        "train_seconds": train_seconds,
        "run": str(run),
        "eval_seeds": seeds,
        "env_kwargs": env_kwargs,
        "summary": summaries,
        "hmcd_minus": differences,
    }
    (out / "results.json").write_text(json.dumps(report, indent=2, default=str))
    print(f"learning curve:  {curve_path}\ntrajectories:    {trajectory_path}\nresults:         {out / 'results.json'}")
    print(f"model and logs:  {run}\ntensorboard:     tensorboard --logdir {out / 'tensorboard'}")
    return report


def _policies(hmcd: HMCD, reference_env: gym.Env, seed: int) -> dict[str, Any]:
    """The policies the main job compares, in its table's order: the trained HMCD, RandomAgent (``seed``) and
    the scripted references on ``reference_env``."""
    return {
        "HMCD": hmcd,
        "RandomAgent": RandomAgent("MlpPolicy", reference_env, seed=seed),
        "hover": make_scripted_policy("hover", reference_env),
        "toward_ris": make_scripted_policy("toward_ris", reference_env),
        "best_scripted": make_scripted_policy("best_scripted", reference_env),
    }


def _hmcd_differences(results: dict[str, list[dict[str, Any]]], n_episodes: int) -> dict[str, dict[str, float]]:
    """HMCD's episode reward minus each other policy's, paired by evaluation episode, printed with what the
    CIs cover (the ``n_episodes`` evaluation episodes of one trained model)."""
    differences = {name: paired_difference(results["HMCD"], episodes) for name, episodes in results.items()}
    del differences["HMCD"]
    for name, difference in differences.items():
        print(
            f"HMCD - {name:<12} episode reward {difference['mean']:+9.2f}  "
            f"95% CI [{difference['low']:+.2f}, {difference['high']:+.2f}] (paired by evaluation episode)"
        )
    print(
        f"These CIs cover this one trained model's {n_episodes} evaluation episodes, not another training run; "
        "a claim about HMCD needs several training seeds (python -m experiments sweep convergence)."
    )
    return differences


def _figures(
    run: Path,
    out: Path,
    env_kwargs: dict[str, Any],
    results: dict[str, list[dict[str, Any]]],
    summaries: dict[str, Any],
    timesteps: int,
    seed: int,
    seeds: list[int],
) -> tuple[Path, Path]:
    """Draw the learning curve (training episodes and evaluations of ``run``, the other policies' evaluation
    means as baselines) and the top view of the first evaluation episode of every policy, under ``out``.

    :return: the two PNGs' paths.
    """
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs).unwrapped
    config = env.config  # type: ignore[attr-defined]
    curve_path = out / "learning_curve.png"
    evaluations = np.load(run / "evaluations.npz")
    plot_learning_curve(
        read_episodes(run / "episodes.csv"),
        curve_path,
        evaluations={"timesteps": evaluations["timesteps"], "mean_reward": evaluations["results"].mean(axis=1)},
        baselines={
            f"{name} (evaluation)": {k: summaries[name][k]["mean"] for k in ("episode_reward", "rate_mbps")}
            for name in ("RandomAgent", "hover", "toward_ris", "best_scripted")
        },
        title=f"HMCD, {timesteps} training slots (seed {seed})",
    )
    trajectory_path = plot_trajectories(
        {name: episodes[0]["uav_positions"] for name, episodes in results.items()},
        out / "trajectories.png",
        area_x=config.uav_area_x_m,
        area_y=config.uav_area_y_m,
        ris_xy=tuple(config.ris_center_m[:2]),
        users={name: episodes[0]["user_positions"] for name, episodes in results.items()},
        title=f"Top view, evaluation episode seed {seeds[0]}",
    )
    return curve_path, trajectory_path
