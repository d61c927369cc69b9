"""rl_zoo3 integration: register the sb3_hmcd algorithms, their Optuna samplers, and a thin experiment manager.

rl_zoo3 has no plugin mechanism for algorithms. :func:`register` adds the classes to the
``ALGOS`` dictionary that ``rl_zoo3.train``, ``rl_zoo3.exp_manager`` and ``rl_zoo3.enjoy`` read (every
module's reference is updated in place), and one Optuna sampler and converter per algorithm to
``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER`` / ``HYPERPARAMS_CONVERTER`` for ``-optimize``.

:func:`install_experiment_manager` swaps in :class:`ExperimentManager`, a subclass of rl_zoo3's with
a few additions (the training loop stays rl_zoo3's own):

- every run gets a folder of its own, even when started in the same second as another
  (:func:`~sb3_hmcd.run_folders.reserve_run_folder`); a run that fails while being set up removes it;
- ``-i`` (continue training) keeps the timestep and episode counters (``reset_num_timesteps=False``;
  ``-n`` then counts the *additional* steps) and loads the replay buffer saved with that model (a
  checkpoint's own ``rl_model_replay_buffer_<N>_steps.pkl``, the final model's ``replay_buffer.pkl``),
  checked against the model before training (:func:`~sb3_hmcd.checkpoints.attach_replay_buffer`); a
  missing or mismatched buffer is an error unless ``resume_without_buffer`` is set;
- ``--save-freq`` checkpoints and the final model are written as consistent pairs (buffer, model,
  manifest; each atomically, :mod:`sb3_hmcd.checkpoints`), with the buffer when ``--save-replay-buffer``
  is given;
- the evaluation env is seeded with ``seed + EVAL_SEED_OFFSET`` so that it is separate from the training
  env, and :class:`~sb3_hmcd.callbacks.DomainMetricsCallback` writes its CSV files into the run folder.

This module never imports the simulator: the env is reached through rl_zoo3's ``--gym-packages``.
"""

from __future__ import annotations

import functools
import importlib
import os
import shutil
from collections.abc import Mapping
from typing import Any

import optuna
import rl_zoo3.exp_manager
import rl_zoo3.hyperparams_opt
import rl_zoo3.utils
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback
from stable_baselines3.common.vec_env import VecEnv

from . import ALGORITHMS, checkpoints
from .callbacks import DomainMetricsCallback
from .run_folders import reserve_run_folder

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

#: rl_zoo3 ``--algo`` name -> class name, read from the registry :data:`sb3_hmcd.ALGORITHMS`.
ALGORITHM_NAMES: dict[str, str] = {name: cls.__name__ for name, cls in ALGORITHMS.items()}

#: Offset between the training seed and the evaluation env's seed.
EVAL_SEED_OFFSET = 10_000

#: ``net_arch`` choices of the samplers (hidden sizes of actor and critic MLPs).
NET_ARCHS: dict[str, list[int]] = {"small": [64, 64], "medium": [256, 256], "big": [400, 300]}


def available_algorithms() -> dict[str, type[BaseAlgorithm]]:
    """A copy of the registry :data:`sb3_hmcd.ALGORITHMS` (rl_zoo3 name -> class)."""
    return dict(ALGORITHMS)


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
@functools.cache
def _continuing(cls: type[BaseAlgorithm]) -> type[BaseAlgorithm]:
    """A subclass of ``cls`` whose ``learn`` keeps the counters (``reset_num_timesteps=False``)."""

    def learn(self: Any, *args: Any, **kwargs: Any) -> Any:
        kwargs.setdefault("reset_num_timesteps", False)
        return cls.learn(self, *args, **kwargs)

    return type(cls.__name__, (cls,), {"learn": learn, "__module__": cls.__module__, "__qualname__": cls.__qualname__})


def checkpoint_replay_buffer(model_path: str) -> str | None:
    """The replay buffer saved with a model, when that file exists: for a checkpoint
    ``<prefix>_<N>_steps.zip`` only its own ``<prefix>_replay_buffer_<N>_steps.pkl`` (never a later
    ``replay_buffer.pkl``), for another model ``replay_buffer.pkl`` in its folder; else None."""
    buffer = checkpoints.replay_buffer_path(model_path)
    return str(buffer) if buffer.is_file() else None


class ExperimentManager(rl_zoo3.exp_manager.ExperimentManager):
    """rl_zoo3's ``ExperimentManager`` plus own run folders, checked resumes, paired checkpoints and a
    separate eval seed.

    See the module docstring; every other behaviour (and every command-line flag) is rl_zoo3's.
    """

    #: Continue with an empty replay buffer when the resumed model has no (matching) buffer.
    resume_without_buffer: bool = False
    _reserved_folder: str | None = None

    def create_log_folder(self) -> None:
        """Reserve a run folder no other run shares (rl_zoo3 picked ``<env>_<N>`` without creating it)."""
        uuid_suffix = os.path.basename(self.save_path)[len(f"{self.env_name}_") :].lstrip("0123456789")
        self.save_path = reserve_run_folder(self.log_path, str(self.env_name), uuid_suffix)
        self._reserved_folder = self.save_path
        self.params_path = f"{self.save_path}/{self.env_name}"
        super().create_log_folder()

    def setup_experiment(self) -> tuple[BaseAlgorithm, dict[str, Any]] | None:
        """rl_zoo3's set-up; when it fails (a damaged model to resume, ...) the new run folder is removed."""
        try:
            return super().setup_experiment()
        except BaseException:
            if self._reserved_folder is not None:
                shutil.rmtree(self._reserved_folder, ignore_errors=True)
            raise

    def save_trained_model(self, model: BaseAlgorithm) -> None:
        """The final model and (with ``--save-replay-buffer``) its buffer as one pair, then rl_zoo3's
        ``VecNormalize`` statistics."""
        print(f"Saving to {self.save_path}")
        checkpoints.save_pair(model, f"{self.save_path}/{self.env_name}.zip", self.save_replay_buffer)
        if self.normalize:
            vec_normalize = model.get_vec_normalize_env()
            assert vec_normalize is not None
            vec_normalize.save(os.path.join(self.params_path, "vecnormalize.pkl"))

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
        for index, callback in enumerate(self.callbacks):
            if type(callback) is CheckpointCallback:  # rl_zoo3's --save-freq checkpoints: written as pairs
                self.callbacks[index] = checkpoints.PairedCheckpointCallback(
                    save_freq=callback.save_freq,
                    save_path=callback.save_path,
                    name_prefix=callback.name_prefix,
                    save_replay_buffer=self.save_replay_buffer,
                    save_vecnormalize=callback.save_vecnormalize,
                    verbose=callback.verbose,
                )
            if isinstance(callback, DomainMetricsCallback) and callback.log_dir is None:
                callback.log_dir = self.save_path

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        """Load the model of ``-i`` and the replay buffer saved with it, both checked before training."""
        print("Loading pretrained agent")
        pair = checkpoints.read_pair(self.trained_agent)
        kwargs = {key: value for key, value in hyperparams.items() if key not in ("policy", "policy_kwargs")}
        model = rl_zoo3.exp_manager.ALGOS[self.algo].load(
            self.trained_agent,
            env=env,
            seed=self.seed,
            tensorboard_log=self.tensorboard_log,
            verbose=self.verbose,
            device=self.device,
            **kwargs,
        )
        if hasattr(model, "load_replay_buffer"):
            checkpoints.attach_replay_buffer(
                model, pair, allow_missing=self.resume_without_buffer, truncate_last_traj=self.truncate_last_trajectory
            )
        # rl_zoo3's learn() calls model.learn(n) with the default reset_num_timesteps=True; a thin
        # subclass (not saved: SB3 stores no class in the zip) turns that default off.
        model.__class__ = _continuing(type(model))
        return model


class _ResumingWithoutBuffer(ExperimentManager):
    resume_without_buffer = True


def install_experiment_manager(resume_without_buffer: bool = False) -> None:
    """Make ``rl_zoo3.train.train()`` build :class:`ExperimentManager` (safe to repeat).

    :param resume_without_buffer: let ``-i`` continue with an empty replay buffer when the model has no
        (matching) one, instead of stopping with an error.
    """
    manager = _ResumingWithoutBuffer if resume_without_buffer else ExperimentManager
    train_module = importlib.import_module("rl_zoo3.train")
    train_module.ExperimentManager = manager  # type: ignore[attr-defined]
