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
   ``python -m experiments.sweep``), writes ``results.json``, a learning-curve PNG and
   a top-view trajectory PNG, and prints where everything went.

Usage: ``python -m experiments.main_job [--timesteps 20000] [--eval-episodes 5] [--seed 0]
[--out outputs/main_job] [--track] [--preset paper] [key=value ...]`` where each ``key=value`` overrides a
:class:`star_ris_uvaa.ScenarioConfig` field (e.g. ``n_uavs=4``) and ``--preset paper`` runs the paper's
modelling and learner choices as written (``StarRisUvaaPaper-v0`` and its zoo-config section).
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.cli import parse_overrides, plain_text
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


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m experiments.main_job`` (the module's usage line)."""
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--timesteps", type=int, default=DEFAULT_TIMESTEPS, help="training budget (slots)")
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/main_job"))
    parser.add_argument("--threads", type=int, default=1, help="torch threads (see docs/training.md)")
    parser.add_argument("--track", action="store_true", help="also track the run in wandb (offline by default)")
    parser.add_argument(
        "--preset",
        choices=sorted(PRESET_ENV_IDS),
        default="default",
        help="'paper': the paper's modelling and learner choices as written (docs/modelling.md)",
    )
    parser.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    return parser


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Train HMCD, evaluate it beside RandomAgent and the scripted references, draw the two figures.

    :param argv: the command line (default ``sys.argv[1:]``), see :func:`build_parser`.
    :return: what ``results.json`` holds: the settings, the run folder, the evaluation seeds, each policy's
        summary and HMCD's paired differences to the others.
    """
    args = build_parser().parse_args(argv)
    env_id = PRESET_ENV_IDS[args.preset]
    env_kwargs = {**star_ris_uvaa.preset_scenario(args.preset), **parse_overrides(args.overrides)}
    out: Path = args.out

    print(
        f"== main job: HMCD on {env_id} {env_kwargs or '(default scenario)'}, "
        f"{args.timesteps} training slots (paper: 300000), seed {args.seed} =="
    )
    run, train_seconds = train_hmcd(out, args.timesteps, args.seed, env_kwargs, args.threads, args.track, env_id)
    print(f"trained in {train_seconds:.0f} s ({args.timesteps / train_seconds:.1f} slots/s); run folder {run}")

    seeds = eval_seeds(args.eval_episodes)
    hmcd = HMCD.load(run / f"{env_id}.zip", device="cpu")
    policies = _policies(hmcd, gym.make(star_ris_uvaa.ENV_ID, **env_kwargs), args.seed)
    results = {name: evaluate(policy, env_kwargs, seeds) for name, policy in policies.items()}
    summaries = {name: summarise(episodes) for name, episodes in results.items()}
    print(format_table(summaries, len(seeds)))
    differences = _hmcd_differences(results, len(seeds))
    curve_path, trajectory_path = _figures(run, out, env_kwargs, results, summaries, args.timesteps, args.seed, seeds)
    report = {
        "timesteps": args.timesteps,
        "seed": args.seed,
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
        "a claim about HMCD needs several training seeds (python -m experiments.sweep convergence)."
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


if __name__ == "__main__":
    main()
