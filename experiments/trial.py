"""One trial of an experiment: train one policy with one seed, evaluate it, write one result file.

A trial is the unit every experiment is made of (algorithm x seed x swept value). It trains through the
project's normal path (the algorithm's ``zoo_configs/<algo>.yml`` with rl_zoo3's conversion, SB3's own
``learn`` loop and :class:`~sb3_hmcd.callbacks.DomainMetricsCallback`), evaluates the deterministic policy
every ``eval_every`` slots and at the end on the shared evaluation seeds, and writes ``result.json`` and its
series, ``series.json.xz`` (:mod:`experiments.result_store`: the sidecar first, each atomically).
Scripted references (``hover``, ``toward_ris``) and ``random`` are trials without training.

With ``checkpoint_every = K`` (a multiple of the episode length) the training runs as consecutive SB3
``learn`` calls of K slots (``reset_num_timesteps=False``; the schedules and eq. 29's progress still count
against the whole budget) and a checkpoint (:mod:`experiments.trial_state`) is written after each; a
trial started again on a folder holding one continues from it, with the same numbers as an
uninterrupted run. :mod:`experiments.sweep` runs trials as Ray Tune trials this way; the ``trial`` verb
(:mod:`experiments.commands.trial`) runs one.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import CallbackList

import star_ris_uvaa
from experiments.algorithms import ALGORITHMS, UNTRAINED, algorithm_class
from experiments.evaluation import EVAL_SEED_BASE, eval_seeds, evaluate
from experiments.provenance import git_commit
from experiments.result_store import RESULT, write_result
from experiments.trial_callbacks import EPISODE_KEYS, EvaluationCurveCallback, WholeBudgetProgress, episode_rows
from experiments.trial_state import checkpoint_folder, load_checkpoint, save_checkpoint
from experiments.zoo_config import make_env, zoo_hyperparams
from sb3_hmcd.callbacks import DomainMetricsCallback
from star_ris_uvaa.episode import load_episode
from star_ris_uvaa.scripted import SCRIPTED_POLICIES, make_scripted_policy

#: Evaluation episodes of the learning curve (a subset of the final evaluation's seeds).
CURVE_EPISODES = 3


@dataclass(frozen=True)
class TrialSpec:
    """What one trial trains and how it is evaluated.

    :param algo: rl_zoo3 name (``hmcd``, ``masac``, ``maddpg``, ``sal``) or an untrained policy
        (``random``, ``hover``, ``toward_ris``).
    :param seed: training seed (networks, exploration, training env).
    :param timesteps: training budget (slots); ignored for untrained policies.
    :param env_kwargs: :class:`~star_ris_uvaa.ScenarioConfig` overrides (the swept scenario value).
    :param hyperparams: overrides of the zoo config (rl_zoo3's ``-params``).
    :param eval_episodes: episodes of the final deterministic evaluation (env seeds from
        ``eval_seed_start``); the learning curve's evaluations use the first three of them.
    :param eval_every: slots between learning-curve evaluations (0: none).
    :param label: name of the configuration in tables (default: the algorithm and its overrides).
    :param eval_seed_start: first env seed of the evaluation episodes: 100000, the tuning episodes (the
        default), or 200000, the held-out episodes results are reported on (docs/statistics.md).
    """

    algo: str
    seed: int = 0
    timesteps: int = 6000
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    eval_episodes: int = 10
    eval_every: int = 0
    label: str = ""
    eval_seed_start: int = EVAL_SEED_BASE

    def __post_init__(self) -> None:
        known = tuple(ALGORITHMS)
        if self.algo not in known:
            raise ValueError(f"TrialSpec.algo must be one of {sorted(known)}, got {self.algo!r}")
        if self.timesteps < 0 or self.eval_episodes < 1 or self.eval_every < 0:
            raise ValueError("TrialSpec needs timesteps >= 0, eval_episodes >= 1 and eval_every >= 0")
        if self.eval_seed_start < 0:
            raise ValueError(f"TrialSpec.eval_seed_start must be >= 0, got {self.eval_seed_start}")
        if not self.label:
            extra = ",".join(f"{k}={v}" for k, v in {**self.hyperparams, **self.env_kwargs}.items())
            object.__setattr__(self, "label", self.algo + (f"[{extra}]" if extra else ""))

    @property
    def trained(self) -> bool:
        """Whether the trial trains a learner."""
        return self.algo not in UNTRAINED

    @property
    def run_name(self) -> str:
        """TensorBoard / wandb run name: the label (algorithm and swept value) and the seed, file-name safe."""
        safe = "".join(c if c.isalnum() or c in "._=-" else "_" for c in self.label).strip("_")
        return f"{safe}_seed{self.seed}"

    @property
    def horizon(self) -> int:
        """Slots per episode of the trial's scenario."""
        return int(star_ris_uvaa.ScenarioConfig.from_kwargs(**self.env_kwargs).horizon)


def resolved_scenario(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Every :class:`~star_ris_uvaa.ScenarioConfig` field of a scenario given by its overrides, as JSON values."""
    config = star_ris_uvaa.ScenarioConfig.from_kwargs(**env_kwargs)
    return dict(json.loads(json.dumps(asdict(config), default=str)))


def recorded_scenario(result: Mapping[str, Any]) -> dict[str, Any]:
    """The whole scenario a result file records (``"scenario"``: every :class:`~star_ris_uvaa.ScenarioConfig`
    field, checked by :mod:`experiments.result_files`).

    :raises KeyError: for a result without one (a file of an older format: :mod:`experiments.results_format`).
    """
    return dict(result["scenario"])


def resolved_hyperparams(spec: TrialSpec) -> dict[str, Any]:
    """The learner's whole configuration as trained: its ``zoo_configs/<algo>.yml`` with the trial's overrides
    on top, as JSON values (``n_timesteps`` left out: the trial's budget is ``spec.timesteps``); ``{}`` for an
    untrained policy."""
    if not spec.trained:
        return {}
    _, _, raw = zoo_hyperparams(spec.algo, spec.hyperparams)
    return {key: value for key, value in json.loads(json.dumps(raw, default=str)).items() if key != "n_timesteps"}


def recorded_hyperparams(result: Mapping[str, Any]) -> dict[str, Any]:
    """The learner's whole configuration a result file records (``"hyperparams"``, as
    :func:`resolved_hyperparams` gives it; ``{}`` for an untrained policy).

    :raises KeyError: for a result without one (a file of an older format: :mod:`experiments.results_format`).
    """
    return dict(result["hyperparams"])


def same_trial(result: Mapping[str, Any], spec: TrialSpec) -> bool:
    """Whether a result file is one of ``spec``: the same algorithm, seed, budget, evaluation and label, and
    the same scenario and learner configuration after resolving (:func:`recorded_scenario`,
    :func:`recorded_hyperparams`), so that ``{}`` and the default spelled out are the same trial, and a
    changed default (of the scenario or of a zoo config) is not."""
    wanted = json.loads(json.dumps(asdict(spec)))
    stored = result["spec"]
    overrides = ("env_kwargs", "hyperparams")
    if any(stored.get(key) != value for key, value in wanted.items() if key not in overrides):
        return False
    if recorded_hyperparams(result) != resolved_hyperparams(spec):
        return False
    return recorded_scenario(result) == resolved_scenario(spec.env_kwargs)


def build_policy(spec: TrialSpec) -> Any:
    """The model (or scripted policy) of a trial, untrained, on a monitored env."""
    env = make_env(spec.env_kwargs)
    if spec.algo in SCRIPTED_POLICIES:
        return make_scripted_policy(spec.algo, env)
    policy, kwargs, _ = zoo_hyperparams(spec.algo, spec.hyperparams)
    warmup = kwargs.get("warmup_policy")
    if isinstance(warmup, str):  # a scripted reference flies the warm-up
        if warmup not in SCRIPTED_POLICIES:
            raise ValueError(f"warmup_policy must name a scripted policy {sorted(SCRIPTED_POLICIES)}, got {warmup!r}")
        kwargs["warmup_policy"] = make_scripted_policy(warmup, env)
    return algorithm_class(spec.algo)(policy, env, seed=spec.seed, device="cpu", verbose=0, **kwargs)


#: ``report(metrics, checkpoint)``: called with progress metrics after each learning-curve point
#: (checkpoint ``None``) and after each checkpoint (its folder, valid until the call returns).
Report = Callable[[dict[str, Any], "Path | None"], None]


def progress_metrics(
    spec: TrialSpec, timesteps: int, history: Sequence[Mapping[str, float]], curve: Sequence[Mapping[str, float]]
) -> dict[str, Any]:
    """What a trial reports while it runs: slots done, the last training episode, the last curve point."""
    metrics: dict[str, Any] = {
        "timesteps": int(timesteps),
        "progress": timesteps / max(spec.timesteps, 1),
        "episodes": len(history),
    }
    if history:
        metrics.update(
            {
                f"train_{key}": float(history[-1][key])
                for key in ("episode_reward", "rate_mbps", "energy_kj")
                if key in history[-1]
            }
        )
    if curve:
        metrics.update({f"eval_{key}": float(value) for key, value in curve[-1].items() if key != "timesteps"})
    return metrics


def run_trial(
    spec: TrialSpec,
    out: Path | None = None,
    threads: int = 1,
    *,
    checkpoint_every: int = 0,
    checkpoint_dir: Path | None = None,
    report: Report | None = None,
    tensorboard_log: Path | None = None,
    save_model: bool = False,
) -> dict[str, Any]:
    """Train (where the policy learns) and evaluate one trial; write ``out / "result.json"`` when ``out`` is given.

    :param spec: the trial.
    :param out: result folder (created): ``result.json`` and its sidecar ``series.json.xz``
        (:func:`~experiments.result_store.write_result`); ``None`` writes nothing.
    :param threads: torch threads of this process.
    :param checkpoint_every: slots between checkpoints (a multiple of the episode length); 0: one ``learn``
        call, no checkpoint.
    :param checkpoint_dir: where the checkpoint is kept (default: a temporary folder); when it already holds
        one of this trial, the training continues from it.
    :param report: called with :func:`progress_metrics` after each curve point and each checkpoint.
    :param tensorboard_log: TensorBoard folder; the run is named :attr:`TrialSpec.run_name`.
    :param save_model: also save the trained model as ``out / "model.zip"`` (never committed).
    :return: the result: ``spec``, ``episodes`` (final evaluation, one row per seed), ``curve`` (learning-curve
        evaluations), ``history`` (training episodes), ``train_seconds``, ``commit``, ``resumed_at``
        (the slot counts this trial was resumed from, empty when it ran in one go).
    """
    th.set_num_threads(threads)
    start = time.perf_counter()
    horizon = spec.horizon
    if checkpoint_every < 0 or checkpoint_every % horizon:
        raise ValueError(f"checkpoint_every={checkpoint_every} must be a multiple of the episode length {horizon}")
    seeds = eval_seeds(spec.eval_episodes, spec.eval_seed_start)
    env_kwargs = dict(spec.env_kwargs)
    metrics, curve = _progress_callbacks(spec, env_kwargs, seeds, report)
    model, earlier_seconds, resumed_at = _model_to_train(spec, checkpoint_every, checkpoint_dir, metrics, curve)

    def elapsed() -> float:
        """Seconds this trial has run, those before a resume included."""
        return earlier_seconds + time.perf_counter() - start

    if tensorboard_log is not None:
        model.tensorboard_log = str(tensorboard_log)
    if spec.trained and spec.timesteps > 0:
        _train(spec, model, metrics, curve, checkpoint_every, checkpoint_dir, report, elapsed, resumed_at)
    train_seconds = elapsed()
    episodes, tracks = _final_evaluation(model, env_kwargs, seeds)
    result = {
        "spec": asdict(spec),
        "label": spec.label,
        "scenario": resolved_scenario(env_kwargs),
        "hyperparams": resolved_hyperparams(spec),
        "episodes": episodes,
        "summary": {key: float(np.mean([row[key] for row in episodes])) for key in EPISODE_KEYS},
        "curve": curve.points,
        "tracks": tracks,
        "history": metrics.history,
        "train_seconds": train_seconds,
        "total_seconds": elapsed(),
        "commit": git_commit(),
        "env_id": star_ris_uvaa.ENV_ID,
        "checkpoint_every": checkpoint_every,
        "resumed_at": resumed_at,
    }
    if out is not None:
        write_result(out / RESULT, result)
        if save_model and spec.trained:
            model.save(out / "model.zip")
    return result


def _progress_callbacks(
    spec: TrialSpec, env_kwargs: dict[str, Any], seeds: Sequence[int], report: Report | None
) -> tuple[DomainMetricsCallback, EvaluationCurveCallback]:
    """The callbacks that record a trial's training episodes and its learning curve (the first
    :data:`CURVE_EPISODES` evaluation seeds every ``eval_every`` slots), calling ``report`` after each point."""
    metrics = DomainMetricsCallback(keep_history=True)

    def on_point(point: dict[str, float]) -> None:
        if report is not None:
            report(progress_metrics(spec, int(point["timesteps"]), metrics.history, curve.points), None)

    curve = EvaluationCurveCallback(
        lambda m: evaluate(m, env_kwargs, seeds[:CURVE_EPISODES]), spec.eval_every, on_point
    )
    return metrics, curve


def _model_to_train(
    spec: TrialSpec,
    checkpoint_every: int,
    checkpoint_dir: Path | None,
    metrics: DomainMetricsCallback,
    curve: EvaluationCurveCallback,
) -> tuple[Any, float, list[int]]:
    """The trial's model, resumed from a checkpoint of this trial in ``checkpoint_dir`` (its history and curve
    points put back into ``metrics`` and ``curve``) or new (:func:`build_policy`).

    :return: the model, the training seconds before this run and the slot counts it was resumed from.
    :raises ValueError: when the checkpoint is of another trial.
    """
    found = checkpoint_folder(checkpoint_dir) if checkpoint_every and spec.trained and checkpoint_dir else None
    if found is None:
        return build_policy(spec), 0.0, []
    model, extra = load_checkpoint(found, algorithm_class(spec.algo))
    if extra["spec"] != asdict(spec):
        raise ValueError(f"{found} holds a checkpoint of {extra['spec']}, not of {asdict(spec)}")
    metrics.history, curve.points = extra["history"], extra["curve"]
    return model, extra["train_seconds"], [*extra["resumed_at"], model.num_timesteps]


def _train(
    spec: TrialSpec,
    model: Any,
    metrics: DomainMetricsCallback,
    curve: EvaluationCurveCallback,
    checkpoint_every: int,
    checkpoint_dir: Path | None,
    report: Report | None,
    elapsed: Callable[[], float],
    resumed_at: list[int],
) -> None:
    """Train ``model`` up to the trial's budget: SB3 ``learn`` calls of ``checkpoint_every`` slots (one call
    when 0), each but the last followed by a checkpoint in ``checkpoint_dir`` (default: a temporary folder)
    holding the history, curve, training seconds so far (``elapsed()``) and ``resumed_at``, then ``report``."""
    every = checkpoint_every or spec.timesteps
    callbacks = CallbackList([metrics, curve, WholeBudgetProgress(spec.timesteps)])
    with tempfile.TemporaryDirectory(prefix="trial-checkpoint-") as scratch:
        folder = checkpoint_dir or Path(scratch) / "checkpoint"
        while model.num_timesteps < spec.timesteps:
            stop = min((model.num_timesteps // every + 1) * every, spec.timesteps)
            model.learn(
                stop - model.num_timesteps,
                callback=callbacks,
                tb_log_name=spec.run_name,
                reset_num_timesteps=model.num_timesteps == 0,
            )
            if checkpoint_every and model.num_timesteps < spec.timesteps:
                extra = {
                    "spec": asdict(spec),
                    "history": metrics.history,
                    "curve": curve.points,
                    "train_seconds": elapsed(),
                    "resumed_at": resumed_at,
                }
                save_checkpoint(folder, model, extra)
                if report is not None:
                    report(progress_metrics(spec, model.num_timesteps, metrics.history, curve.points), folder)


def _final_evaluation(
    model: Any, env_kwargs: dict[str, Any], seeds: Sequence[int]
) -> tuple[list[dict[str, float]], dict[str, Any]]:
    """The deterministic policy on every evaluation seed: one row per episode (:func:`episode_rows`) and the
    first episode's tracks."""
    with tempfile.TemporaryDirectory(prefix="trial-episodes-") as recorded:
        evaluated = evaluate(model, env_kwargs, seeds, record_folder=Path(recorded))
        first = evaluated[0]
        excitation = load_episode(first["episode_file"]).excitation
    episodes = episode_rows(evaluated)
    # The first evaluation episode's tracks (m, to the centimetre), for trajectory figures without retraining,
    # and the excitation weights I_m flown in each slot, (slots, N), to the thousandth.
    tracks = {
        "seed": int(first["seed"]),
        "uav_positions": np.round(first["uav_positions"], 2).tolist(),
        "user_positions": np.round(first["user_positions"], 2).tolist(),
        "excitation": np.round(excitation, 3).tolist(),
    }
    return episodes, tracks
