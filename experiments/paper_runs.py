"""Building blocks of :mod:`experiments.paper`: zoo hyperparameters, one training run, seed aggregation.

- :func:`zoo_hyperparams` reads ``zoo_configs/<algo>.yml`` (the single source of the paper's
  hyperparameters, the file ``python -m sb3_hmcd.train`` trains with) and converts it as
  ``rl_zoo3.exp_manager.ExperimentManager`` does: schedules through rl_zoo3's own
  ``_preprocess_schedules``, ``train_freq`` lists to tuples, ``policy_kwargs`` / ``replay_buffer_*``
  strings read in ``rl_zoo3.exp_manager``'s namespace (without ``eval``: :func:`safe_value` accepts
  literals, ``dict(...)`` and class names such as ``nn.Tanh``, nothing that runs), a dotted ``policy`` resolved with
  ``rl_zoo3.utils.get_class_by_name``; ``n_timesteps``, ``callback`` and ``policy`` are not
  constructor keywords and are dropped (the policy becomes the first argument).
- :func:`train_run` builds the algorithm on a monitored ``StarRisUvaa-v0`` and runs
  ``model.learn(..., callback=DomainMetricsCallback())`` in-process (SB3's own loop).
- :func:`evaluate_run` evaluates it deterministically with :func:`experiments.evaluation.evaluate` on
  shared env seeds; :func:`reward_curves` stacks the per-episode training rewards of several seeds.
"""

from __future__ import annotations

import ast
import copy
import time
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import rl_zoo3.exp_manager
import yaml
from rl_zoo3.utils import get_class_by_name
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.monitor import Monitor

import star_ris_uvaa
from experiments.algorithms import ALGORITHMS, algorithm_class
from experiments.evaluation import evaluate
from experiments.plotting import moving_average
from sb3_hmcd.callbacks import DomainMetricsCallback
from sb3_hmcd.train import CONFIG_DIR as TRAIN_CONFIG_DIR

#: The rl-zoo configs, one per algorithm (``zoo_configs/``, the launcher's defaults).
CONFIG_DIR = TRAIN_CONFIG_DIR
#: Config keys that are not constructor keywords (rl_zoo3 consumes them itself).
DROPPED_KEYS = frozenset({"n_timesteps", "callback", "policy"})
#: rl_zoo3 keys that change the env or its wrappers; the paper's configs use none, so they are refused
#: rather than silently ignored.
UNSUPPORTED_KEYS = frozenset(
    {
        "n_envs",
        "normalize",
        "env_wrapper",
        "vec_env_wrapper",
        "frame_stack",
        "monitor_kwargs",
        "noise_type",
        "noise_std",
    }
)


def safe_value(text: str, namespace: Mapping[str, Any], what: str) -> Any:
    """The value of an rl_zoo3 hyperparameter string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``
    without ``eval``: Python literals, ``dict(key=value, ...)`` and dotted names of classes in ``namespace``
    (``nn.Tanh``, ``th.nn.ReLU``); calls, operators and private names are refused.

    :param what: the key, named in the error.
    :raises ValueError: for anything else (the expression is never run).
    """

    def refuse(node: ast.AST) -> ValueError:
        return ValueError(
            f"{what}={text!r}: {ast.unparse(node)!r} is not allowed; use literals, dict(...) and class names "
            "(e.g. nn.ReLU)"
        )

    def resolve(node: ast.expr) -> Any:
        if isinstance(node, ast.Name) and not node.id.startswith("_") and node.id in namespace:
            return namespace[node.id]
        if isinstance(node, ast.Attribute) and not node.attr.startswith("_"):
            owner = resolve(node.value)
            if isinstance(owner, (types.ModuleType, type)) and hasattr(owner, node.attr):
                return getattr(owner, node.attr)
        raise refuse(node)

    def value(node: ast.expr) -> Any:
        if isinstance(node, (ast.Constant, ast.List, ast.Tuple, ast.Set, ast.Dict, ast.UnaryOp)):
            try:
                return ast.literal_eval(node)
            except ValueError:
                if isinstance(node, ast.List):
                    return [value(item) for item in node.elts]
                if isinstance(node, ast.Tuple):
                    return tuple(value(item) for item in node.elts)
                if isinstance(node, ast.Dict) and all(key is not None for key in node.keys):
                    return {value(key): value(item) for key, item in zip(node.keys, node.values)}  # type: ignore[arg-type]
                raise refuse(node) from None
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
            if any(keyword.arg is None for keyword in node.keywords):
                raise refuse(node)
            return {keyword.arg: value(keyword.value) for keyword in node.keywords}
        if isinstance(node, (ast.Name, ast.Attribute)):
            resolved = resolve(node)
            if isinstance(resolved, type):
                return resolved
        raise refuse(node)

    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        raise ValueError(f"{what}={text!r}: not a Python expression ({error.msg})") from error
    return value(tree.body)


def read_zoo_config(algo: str, config_dir: Path = CONFIG_DIR, env_id: str = star_ris_uvaa.ENV_ID) -> dict[str, Any]:
    """The raw ``env_id`` entry of ``<config_dir>/<algo>.yml`` (``yaml.safe_load``, as rl_zoo3)."""
    known = [name for name, algorithm in ALGORITHMS.items() if algorithm.class_name is not None]
    if algo not in known:
        raise ValueError(f"unknown algorithm {algo!r}; choose from {sorted(known)}")
    with open(config_dir / f"{algo}.yml") as handle:
        entries = yaml.safe_load(handle)
    if env_id not in entries:
        raise ValueError(f"{config_dir / f'{algo}.yml'} has no section for {env_id!r}")
    return dict(entries[env_id])


def paper_timesteps(algo: str, config_dir: Path = CONFIG_DIR) -> int:
    """The config's ``n_timesteps`` (the paper's budget for the learners: 300,000 slots)."""
    return int(read_zoo_config(algo, config_dir)["n_timesteps"])


def zoo_hyperparams(
    algo: str, overrides: Mapping[str, Any] | None = None, config_dir: Path = CONFIG_DIR
) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    """The constructor arguments of ``algo`` exactly as rl_zoo3 would build them from its config.

    :param algo: rl_zoo3 name (``hmcd``, ``masac``, ``maddpg``, ``sal``, ``random``).
    :param overrides: values replacing the config's (rl_zoo3's ``-params``), applied before conversion.
    :param config_dir: folder of the YAML files.
    :return: ``(policy, kwargs, raw)``: the policy (alias string or class), the converted keyword
        arguments, and the plain values (config plus overrides, dropped keys included) for reports.
    :raises ValueError: for an rl_zoo3 key that changes the env (``normalize``, wrappers, ...).
    """
    raw = {**read_zoo_config(algo, config_dir), **(overrides or {})}
    unsupported = sorted(UNSUPPORTED_KEYS & raw.keys())
    if unsupported:
        raise ValueError(f"{algo}.yml: keys {unsupported} change the env; run it with python -m sb3_hmcd.train")
    policy = raw.get("policy", "MlpPolicy")
    if isinstance(policy, str) and "." in policy:
        policy = get_class_by_name(policy)
    kwargs = {key: copy.deepcopy(value) for key, value in raw.items() if key not in DROPPED_KEYS | {"env_kwargs"}}
    kwargs = rl_zoo3.exp_manager.ExperimentManager._preprocess_schedules(kwargs)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    namespace = vars(rl_zoo3.exp_manager)  # rl_zoo3 evaluates these strings in its own module; we only read
    for key in ("policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = safe_value(kwargs[key], namespace, key)
    return policy, kwargs, raw


def make_env(env_kwargs: Mapping[str, Any]) -> gym.Env:
    """``StarRisUvaa-v0`` with ``env_kwargs``, wrapped in SB3's ``Monitor`` (episode rewards in ``info``)."""
    return Monitor(gym.make(star_ris_uvaa.ENV_ID, **env_kwargs))


@dataclass
class Run:
    """One training run (or, for Random, one untrained policy).

    :ivar algo: rl_zoo3 name.
    :ivar seed: training seed (SB3's ``seed``: networks, exploration, training env).
    :ivar model: the algorithm.
    :ivar history: one row per training episode (:class:`~sb3_hmcd.callbacks.DomainMetricsCallback`).
    :ivar train_seconds: wall time of ``learn`` (s).
    :ivar timesteps: training slots.
    :ivar hyperparams: plain config values used (for the report).
    """

    algo: str
    seed: int
    model: BaseAlgorithm
    history: list[dict[str, float]] = field(default_factory=list)
    train_seconds: float = 0.0
    timesteps: int = 0
    hyperparams: dict[str, Any] = field(default_factory=dict)

    @property
    def env_config(self) -> Any:
        """The :class:`~star_ris_uvaa.ScenarioConfig` of the env the model was built on (read back)."""
        env = self.model.get_env()
        assert env is not None
        return env.get_attr("config")[0]


def train_run(
    algo: str,
    env_kwargs: Mapping[str, Any],
    timesteps: int,
    seed: int,
    overrides: Mapping[str, Any] | None = None,
) -> Run:
    """Build ``algo`` from its zoo config and train it for ``timesteps`` slots (Random: built, not trained).

    :param algo: rl_zoo3 name.
    :param env_kwargs: :class:`~star_ris_uvaa.ScenarioConfig` overrides.
    :param timesteps: training budget (slots); ignored for ``random``.
    :param seed: SB3 seed.
    :param overrides: hyperparameter overrides (``-params``).
    :return: the :class:`Run`.
    """
    policy, kwargs, raw = zoo_hyperparams(algo, overrides)
    cls = algorithm_class(algo)
    model = cls(policy, make_env(env_kwargs), seed=seed, device="cpu", verbose=0, **kwargs)
    run = Run(algo, seed, model, hyperparams=raw)
    if algo == "random":
        return run
    callback = DomainMetricsCallback(keep_history=True)
    start = time.perf_counter()
    model.learn(int(timesteps), callback=callback)
    run.train_seconds = time.perf_counter() - start
    run.history, run.timesteps = callback.history, int(timesteps)
    return run


def evaluate_run(run: Run, env_kwargs: Mapping[str, Any], seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Deterministic evaluation episodes of ``run.model`` on ``seeds`` (:func:`experiments.evaluation.evaluate`)."""
    return evaluate(run.model, dict(env_kwargs), seeds, deterministic=True)


def reward_curves(histories: Sequence[Sequence[Mapping[str, float]]], window: int) -> dict[str, Any]:
    """Per-episode training rewards of several seeds, smoothed, with the mean and std over seeds.

    :param histories: :attr:`Run.history` of the runs of one configuration, one per seed (same budget
        and horizon; the curves are cut to the shortest).
    :param window: episodes of the trailing moving average (1: no smoothing).
    :return: ``episodes`` (1-based), ``timesteps``, ``reward_per_seed`` (raw, ``(seeds, E)``),
        ``smoothed_per_seed``, ``reward_mean``, ``reward_std`` (of the smoothed curves over seeds),
        and the same mean / std for the sum rate (``rate_mbps_*``) and energy (``energy_kj_*``), as lists.
    """
    n_episodes = min(len(history) for history in histories)
    if n_episodes == 0:
        raise ValueError("no training episode finished: raise --timesteps above the horizon")

    def column(key: str) -> np.ndarray:
        return np.array([[row[key] for row in history[:n_episodes]] for history in histories], dtype=float)

    rewards = column("episode_reward")
    smoothed = moving_average(rewards, window)
    curves: dict[str, Any] = {
        "episodes": list(range(1, n_episodes + 1)),
        "timesteps": column("timesteps")[0].tolist(),
        "reward_per_seed": rewards.tolist(),
        "smoothed_per_seed": smoothed.tolist(),
        "reward_mean": smoothed.mean(axis=0).tolist(),
        "reward_std": smoothed.std(axis=0).tolist(),
    }
    for key in ("rate_mbps", "energy_kj"):
        values = moving_average(column(key), window)
        curves[f"{key}_mean"], curves[f"{key}_std"] = values.mean(axis=0).tolist(), values.std(axis=0).tolist()
    return curves
