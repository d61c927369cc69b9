"""One trial of an experiment: train one policy with one seed, evaluate it, write one result file.

A trial is the unit every experiment is made of (algorithm x seed x swept value). It trains through the
project's normal path (the algorithm's ``zoo_configs/<algo>.yml`` with rl_zoo3's conversion, SB3's own
``learn`` loop and :class:`~sb3_hmcd.callbacks.DomainMetricsCallback`), evaluates the deterministic policy
every ``eval_every`` slots and at the end on the shared evaluation seeds, and writes ``result.json``
atomically. Scripted references (``hover``, ``toward_ris``) and ``random`` are trials without training.

Usage (one trial)::

    python -m experiments.trial --algo hmcd --seed 0 --timesteps 6000 --out results/ab/hmcd_s0 \\
        [--param velocity_transition=False ...] [--env n_uavs=4 ...]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

import star_ris_uvaa
from experiments.main_job import COLUMNS, evaluate
from experiments.one_episode import parse_overrides
from experiments.paper_runs import eval_seeds, make_env, zoo_hyperparams
from sb3_hmcd.callbacks import DomainMetricsCallback
from sb3_hmcd.zoo import available_algorithms
from star_ris_uvaa.scripted import SCRIPTED_POLICIES, make_scripted_policy

#: Policies evaluated without training: the scripted references and the random baseline.
UNTRAINED = (*SCRIPTED_POLICIES, "random")
#: Evaluation episodes of the learning curve (a subset of the final evaluation's seeds).
CURVE_EPISODES = 3
#: Episode columns kept in result files (the table's, plus the constraint counts).
EPISODE_KEYS = (*(key for key, _ in COLUMNS), "out_of_bounds", "collisions")


@dataclass(frozen=True)
class TrialSpec:
    """What one trial trains and how it is evaluated.

    :param algo: rl_zoo3 name (``hmcd``, ``masac``, ``maddpg``, ``sal``) or an untrained policy
        (``random``, ``hover``, ``toward_ris``).
    :param seed: training seed (networks, exploration, training env).
    :param timesteps: training budget (slots); ignored for untrained policies.
    :param env_kwargs: :class:`~star_ris_uvaa.ScenarioConfig` overrides (the swept scenario value).
    :param hyperparams: overrides of the zoo config (rl_zoo3's ``-params``).
    :param eval_episodes: episodes of the final deterministic evaluation (seeds ``100000 ..``).
    :param eval_every: slots between learning-curve evaluations (0: none).
    :param label: name of the configuration in tables (default: the algorithm and its overrides).
    """

    algo: str
    seed: int = 0
    timesteps: int = 6000
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    eval_episodes: int = 10
    eval_every: int = 0
    label: str = ""

    def __post_init__(self) -> None:
        known = (*available_algorithms(), *SCRIPTED_POLICIES)
        if self.algo not in known:
            raise ValueError(f"TrialSpec.algo must be one of {sorted(known)}, got {self.algo!r}")
        if self.timesteps < 0 or self.eval_episodes < 1 or self.eval_every < 0:
            raise ValueError("TrialSpec needs timesteps >= 0, eval_episodes >= 1 and eval_every >= 0")
        if not self.label:
            extra = ",".join(f"{k}={v}" for k, v in {**self.hyperparams, **self.env_kwargs}.items())
            object.__setattr__(self, "label", self.algo + (f"[{extra}]" if extra else ""))

    @property
    def trained(self) -> bool:
        """Whether the trial trains a learner."""
        return self.algo not in UNTRAINED


def episode_rows(episodes: Sequence[Mapping[str, Any]]) -> list[dict[str, float]]:
    """The per-episode numbers kept in a result file (seed and :data:`EPISODE_KEYS`, without the tracks)."""
    return [{"seed": int(e["seed"]), **{key: float(e[key]) for key in EPISODE_KEYS if key in e}} for e in episodes]


class EvaluationCurveCallback(BaseCallback):
    """Every ``every`` slots, evaluate the deterministic policy on fixed seeds and keep the means.

    :param evaluate_now: function of the model returning the evaluation episodes.
    :param every: slots between evaluations.
    """

    def __init__(self, evaluate_now: Callable[[Any], list[dict[str, Any]]], every: int) -> None:
        super().__init__()
        self.evaluate_now = evaluate_now
        self.every = every
        self.points: list[dict[str, float]] = []

    def _on_step(self) -> bool:
        if self.every and self.num_timesteps % self.every == 0:
            rows = episode_rows(self.evaluate_now(self.model))
            means = {key: float(np.mean([row[key] for row in rows])) for key in EPISODE_KEYS}
            self.points.append({"timesteps": float(self.num_timesteps), **means})
        return True


def git_commit() -> str:
    """The repository's commit (with ``+dirty`` when the tree has changes), or ``unknown``."""
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def write_json_atomically(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file, fsync and rename (never half-written)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            json.dump(data, stream, indent=1, default=str)
            stream.flush()
            os.fsync(stream.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 would make result files private
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def build_policy(spec: TrialSpec, tensorboard: Path | None = None) -> Any:
    """The model (or scripted policy) of a trial, untrained, on a monitored env; TensorBoard logs in ``tensorboard``."""
    env = make_env(spec.env_kwargs)
    if spec.algo in SCRIPTED_POLICIES:
        return make_scripted_policy(spec.algo, env)
    policy, kwargs, _ = zoo_hyperparams(spec.algo, spec.hyperparams)
    cls = available_algorithms()[spec.algo]
    log = None if tensorboard is None else str(tensorboard)
    return cls(policy, env, seed=spec.seed, device="cpu", verbose=0, tensorboard_log=log, **kwargs)


def run_trial(
    spec: TrialSpec,
    out: Path | None = None,
    threads: int = 1,
    tensorboard: Path | None = None,
    save_model: bool = False,
) -> dict[str, Any]:
    """Train (where the policy learns) and evaluate one trial; write ``out / "result.json"`` when ``out`` is given.

    :param spec: the trial.
    :param out: result folder (created); ``None`` writes nothing.
    :param threads: torch threads of this process.
    :param tensorboard: TensorBoard folder; the run is named ``<label>_seed<seed>`` (``None``: no logs).
    :param save_model: also save the trained model as ``out / "model.zip"`` (never committed).
    :return: the result: ``spec``, ``episodes`` (final evaluation, one row per seed), ``curve`` (learning-curve
        evaluations), ``history`` (training episodes), ``train_seconds``, ``commit``.
    """
    th.set_num_threads(threads)
    start = time.perf_counter()
    model = build_policy(spec, tensorboard)
    seeds = eval_seeds(spec.eval_episodes)
    env_kwargs = dict(spec.env_kwargs)
    curve = EvaluationCurveCallback(lambda m: evaluate(m, env_kwargs, seeds[:CURVE_EPISODES]), spec.eval_every)
    metrics = DomainMetricsCallback(keep_history=True)
    if spec.trained and spec.timesteps > 0:
        model.learn(
            spec.timesteps, callback=CallbackList([metrics, curve]), tb_log_name=f"{spec.label}_seed{spec.seed}"
        )
    train_seconds = time.perf_counter() - start
    evaluated = evaluate(model, env_kwargs, seeds)
    episodes = episode_rows(evaluated)
    first = evaluated[0]
    result = {
        "spec": asdict(spec),
        "label": spec.label,
        "episodes": episodes,
        "summary": {key: float(np.mean([row[key] for row in episodes])) for key in EPISODE_KEYS},
        "curve": curve.points,
        # The first evaluation episode's tracks (m, to the centimetre), for trajectory figures without retraining.
        "tracks": {
            "seed": int(first["seed"]),
            "uav_positions": np.round(first["uav_positions"], 2).tolist(),
            "user_positions": np.round(first["user_positions"], 2).tolist(),
        },
        "history": metrics.history,
        "train_seconds": train_seconds,
        "total_seconds": time.perf_counter() - start,
        "commit": git_commit(),
        "env_id": star_ris_uvaa.ENV_ID,
    }
    if out is not None:
        write_json_atomically(out / "result.json", result)
        if save_model and spec.trained:
            model.save(out / "model.zip")
    return result


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", required=True, help=f"learner or one of {list(UNTRAINED)}")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=6000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--eval-every", type=int, default=0, help="slots between learning-curve evaluations")
    parser.add_argument("--param", nargs="*", default=[], help="zoo hyperparameter overrides key=value")
    parser.add_argument("--env", nargs="*", default=[], help="ScenarioConfig overrides key=value")
    parser.add_argument("--label", default="")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--tensorboard", type=Path, default=None, help="TensorBoard log folder")
    parser.add_argument("--save-model", action="store_true", help="save the trained model as OUT/model.zip")
    args = parser.parse_args(argv)
    spec = TrialSpec(args.algo, args.seed, args.timesteps, parse_overrides(args.env), parse_overrides(args.param),
                     args.eval_episodes, args.eval_every, args.label)  # fmt: skip
    result = run_trial(spec, args.out, args.threads, args.tensorboard, args.save_model)
    summary = "  ".join(f"{key} {value:.3f}" for key, value in result["summary"].items())
    print(f"{spec.label} seed {spec.seed}: {summary}  ({result['total_seconds']:.0f} s)")
    return result


if __name__ == "__main__":
    main()
