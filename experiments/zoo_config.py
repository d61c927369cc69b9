"""The learners' hyperparameters as rl_zoo3 builds them, read from ``zoo_configs/<algo>.yml``, and the env a
trial trains on.

- :func:`zoo_hyperparams` reads ``zoo_configs/<algo>.yml`` (the single source of the paper's
  hyperparameters, the file ``python -m sb3_hmcd.train`` trains with) and converts it as
  ``rl_zoo3.exp_manager.ExperimentManager`` does: schedules through rl_zoo3's own
  ``_preprocess_schedules``, ``train_freq`` lists to tuples, ``policy_kwargs`` / ``replay_buffer_*``
  strings read in ``rl_zoo3.exp_manager``'s namespace (without ``eval``: :func:`safe_value` accepts
  literals, ``dict(...)`` and class names such as ``nn.Tanh``, nothing that runs), a dotted ``policy`` resolved with
  ``rl_zoo3.utils.get_class_by_name``; ``n_timesteps``, ``callback`` and ``policy`` are not
  constructor keywords and are dropped (the policy becomes the first argument).
- :func:`paper_timesteps` is a config's ``n_timesteps``, the paper's budget.
- :func:`make_env` is the monitored ``StarRisUvaa-v0`` of a scenario.
"""

from __future__ import annotations

import ast
import copy
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import rl_zoo3.exp_manager
import yaml
from rl_zoo3.utils import get_class_by_name
from stable_baselines3.common.monitor import Monitor

import star_ris_uvaa
from experiments.algorithms import ALGORITHMS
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
