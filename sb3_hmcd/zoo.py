"""rl_zoo3 integration: register the sb3_hmcd algorithms, their Optuna samplers, and a thin experiment manager.

rl_zoo3 has no plugin mechanism for algorithms. :func:`register` adds the classes to the
``ALGOS`` dictionary that ``rl_zoo3.train``, ``rl_zoo3.exp_manager`` and ``rl_zoo3.enjoy`` read (every
module's reference is updated in place), and one Optuna sampler and converter per algorithm to
``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER`` / ``HYPERPARAMS_CONVERTER`` for ``-optimize``.

:func:`install_experiment_manager` swaps in :class:`ExperimentManager`, a subclass of rl_zoo3's with
three small additions (the training loop stays rl_zoo3's own):

- ``-i`` (continue training) keeps the timestep and episode counters (``reset_num_timesteps=False``;
  ``-n`` then counts the *additional* steps), and also finds the replay buffer of a checkpoint
  (``rl_model_replay_buffer_<N>_steps.pkl`` beside ``rl_model_<N>_steps.zip``);
- ``--save-freq`` checkpoints include the replay buffer when ``--save-replay-buffer`` is given;
- the evaluation env is seeded with ``seed + EVAL_SEED_OFFSET`` so that it is separate from the training
  env, and :class:`~sb3_hmcd.callbacks.DomainMetricsCallback` writes its CSV files into the run folder.

This module never imports the simulator: the env is reached through rl_zoo3's ``--gym-packages``.
"""

from __future__ import annotations

import functools
import importlib
import os
import re
from collections.abc import Mapping
from typing import Any

import optuna
import rl_zoo3.exp_manager
import rl_zoo3.hyperparams_opt
import rl_zoo3.utils
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.vec_env import VecEnv

from .callbacks import DomainMetricsCallback

__all__ = [
    "ALGORITHM_NAMES",
    "EVAL_SEED_OFFSET",
    "NET_ARCHS",
    "SAMPLERS",
    "ExperimentManager",
    "available_algorithms",
    "install_experiment_manager",
    "register",
]

#: rl_zoo3 ``--algo`` name -> class name exported by :mod:`sb3_hmcd`.
ALGORITHM_NAMES: dict[str, str] = {
    "hmcd": "HMCD",
    "masac": "MASAC",
    "maddpg": "MADDPG",
    "sal": "SAL",
    "random": "RandomAgent",
}

#: Offset between the training seed and the evaluation env's seed.
EVAL_SEED_OFFSET = 10_000

#: ``net_arch`` choices of the samplers (hidden sizes of actor and critic MLPs).
NET_ARCHS: dict[str, list[int]] = {"small": [64, 64], "medium": [256, 256], "big": [400, 300]}


def available_algorithms() -> dict[str, type[BaseAlgorithm]]:
    """The algorithms of :data:`ALGORITHM_NAMES` that :mod:`sb3_hmcd` exports (rl_zoo3 name -> class)."""
    package = importlib.import_module("sb3_hmcd")
    found: dict[str, type[BaseAlgorithm]] = {}
    for name, attribute in ALGORITHM_NAMES.items():
        cls = getattr(package, attribute, None)
        if isinstance(cls, type) and issubclass(cls, BaseAlgorithm):
            found[name] = cls
    return found


# --------------------------------------------------------------------------- Optuna samplers / converters
def convert_offpolicy_params(params: dict[str, Any]) -> dict[str, Any]:
    """Optuna trial parameters of the samplers below -> constructor keywords (also for ``--trial-id``):
    ``net_arch`` and ``attention_dim`` go into ``policy_kwargs``, ``gradient_steps`` follows ``train_freq``."""
    hyperparams = dict(params)
    if "train_freq" in hyperparams:
        hyperparams["gradient_steps"] = hyperparams["train_freq"]
    policy_kwargs: dict[str, Any] = {}
    if "net_arch" in hyperparams:
        policy_kwargs["net_arch"] = NET_ARCHS[hyperparams.pop("net_arch")]
    if "attention_dim" in hyperparams:
        policy_kwargs["attention_dim"] = hyperparams.pop("attention_dim")
    if policy_kwargs:
        hyperparams["policy_kwargs"] = policy_kwargs
    return hyperparams


def _suggest_common(trial: optuna.Trial) -> dict[str, Any]:
    """Shared search space, centred on the paper's Sec. VI-A values: learning rate around 7e-4, the
    discount factors the paper compares (Fig. 2b), batch around 256, soft-update coefficient around 0.005."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.99, 0.999]),
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256, 512]),
        "tau": trial.suggest_float("tau", 1e-3, 0.05, log=True),
        "train_freq": trial.suggest_categorical("train_freq", [1, 2, 4]),
        "net_arch": trial.suggest_categorical("net_arch", list(NET_ARCHS)),
    }


def sample_soft_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """MASAC and SAL: the shared space plus a fixed entropy temperature around the paper's 0.01."""
    params = _suggest_common(trial)
    params["ent_coef"] = trial.suggest_float("ent_coef", 1e-3, 0.1, log=True)
    return convert_offpolicy_params(params)


def sample_hmcd_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """HMCD: :func:`sample_soft_params` plus the attention size ``d_k`` of the critic (eq. 28)."""
    params = _suggest_common(trial)
    params["ent_coef"] = trial.suggest_float("ent_coef", 1e-3, 0.1, log=True)
    params["attention_dim"] = trial.suggest_categorical("attention_dim", [32, 64, 128])
    return convert_offpolicy_params(params)


def sample_maddpg_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """MADDPG: the shared space plus the std of its Gaussian exploration noise (0.01 in the paper)."""
    params = _suggest_common(trial)
    params["exploration_std"] = trial.suggest_float("exploration_std", 0.005, 0.3, log=True)
    return convert_offpolicy_params(params)


def sample_no_params(
    trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """RandomAgent has nothing to tune; its trials only measure the random policy."""
    return {}


#: rl_zoo3 name -> (sampler, converter).
SAMPLERS: dict[str, tuple[Any, Any]] = {
    "hmcd": (sample_hmcd_params, convert_offpolicy_params),
    "masac": (sample_soft_params, convert_offpolicy_params),
    "sal": (sample_soft_params, convert_offpolicy_params),
    "maddpg": (sample_maddpg_params, convert_offpolicy_params),
    "random": (sample_no_params, convert_offpolicy_params),
}


def _modules_holding_algos() -> list[Any]:
    """Every rl_zoo3 module with a module-level ``ALGOS`` (they normally share one dict)."""
    names = ["rl_zoo3", "rl_zoo3.utils", "rl_zoo3.exp_manager", "rl_zoo3.train", "rl_zoo3.enjoy"]
    return [importlib.import_module(name) for name in names]


def register(algorithms: Mapping[str, type[BaseAlgorithm]] | None = None) -> dict[str, type[BaseAlgorithm]]:
    """Make algorithms known to rl_zoo3 (safe to repeat).

    :param algorithms: rl_zoo3 name -> class; default :func:`available_algorithms`. Names of
        :data:`SAMPLERS` also get their Optuna sampler and converter.
    :return: the registered mapping.
    """
    chosen = dict(available_algorithms() if algorithms is None else algorithms)
    for module in _modules_holding_algos():
        table = getattr(module, "ALGOS", None)
        if isinstance(table, dict):
            table.update(chosen)
    for name in chosen:
        if name in SAMPLERS:
            sampler, converter = SAMPLERS[name]
            rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[name] = sampler
            rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER[name] = converter
    return chosen


# --------------------------------------------------------------------------- experiment manager
_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")


@functools.cache
def _continuing(cls: type[BaseAlgorithm]) -> type[BaseAlgorithm]:
    """A subclass of ``cls`` whose ``learn`` keeps the counters (``reset_num_timesteps=False``)."""

    def learn(self: Any, *args: Any, **kwargs: Any) -> Any:
        kwargs.setdefault("reset_num_timesteps", False)
        return cls.learn(self, *args, **kwargs)

    return type(cls.__name__, (cls,), {"learn": learn, "__module__": cls.__module__, "__qualname__": cls.__qualname__})


def checkpoint_replay_buffer(model_path: str) -> str | None:
    """The replay buffer saved with a model: for a checkpoint ``<prefix>_<N>_steps.zip`` the
    ``CheckpointCallback`` file ``<prefix>_replay_buffer_<N>_steps.pkl`` when it exists, otherwise
    ``replay_buffer.pkl`` in the model's folder; None when there is neither."""
    folder, name = os.path.split(model_path)
    final = os.path.join(folder, "replay_buffer.pkl")
    match = _CHECKPOINT.match(name)
    if match:
        buffer = os.path.join(folder, f"{match['prefix']}_replay_buffer_{match['steps']}_steps.pkl")
        if os.path.isfile(buffer):
            return buffer
    return final if os.path.isfile(final) else None


class ExperimentManager(rl_zoo3.exp_manager.ExperimentManager):
    """rl_zoo3's ``ExperimentManager`` plus resume counters, checkpointed buffers and a separate eval seed.

    See the module docstring; every other behaviour (and every command-line flag) is rl_zoo3's.
    """

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        """rl_zoo3's env factory; the evaluation env gets ``seed + EVAL_SEED_OFFSET``."""
        if not eval_env:
            return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
        seed = self.seed
        self.seed = seed + EVAL_SEED_OFFSET
        try:
            return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
        finally:
            self.seed = seed

    def create_callbacks(self) -> None:
        """rl_zoo3's callbacks, with replay-buffer checkpoints and CSV folders filled in."""
        super().create_callbacks()
        for callback in self.callbacks:
            if isinstance(callback, CheckpointCallback) and self.save_replay_buffer:
                callback.save_replay_buffer = True
            if isinstance(callback, DomainMetricsCallback) and callback.log_dir is None:
                callback.log_dir = self.save_path

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        model = super()._load_pretrained_agent(hyperparams, env)
        final = os.path.join(os.path.dirname(self.trained_agent), "replay_buffer.pkl")
        buffer = checkpoint_replay_buffer(self.trained_agent)
        if buffer is not None and buffer != final and hasattr(model, "load_replay_buffer"):
            print(f"Loading replay buffer {buffer}")
            model.load_replay_buffer(buffer, truncate_last_traj=self.truncate_last_trajectory)
        # rl_zoo3's learn() calls model.learn(n) with the default reset_num_timesteps=True; a thin
        # subclass (not saved: SB3 stores no class in the zip) turns that default off.
        model.__class__ = _continuing(type(model))
        return model


def install_experiment_manager() -> None:
    """Make ``rl_zoo3.train.train()`` build :class:`ExperimentManager` (safe to repeat)."""
    train_module = importlib.import_module("rl_zoo3.train")
    train_module.ExperimentManager = ExperimentManager  # type: ignore[attr-defined]
