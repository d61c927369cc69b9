"""``python -m sb3_hmcd.enjoy`` / ``hmcd-enjoy``: rl_zoo3's ``enjoy`` with the sb3_hmcd algorithms.

Every rl_zoo3 ``enjoy`` flag works (``--algo``, ``--env``, ``-f``, ``--exp-id``, ``--load-best``,
``--load-checkpoint``, ``-n``, ``--env-kwargs``, ``--deterministic``, ...). Defaults differ from rl_zoo3's
where its own would not fit this project: ``--algo hmcd``, ``--env StarRisUvaa-v0``, ``-f logs`` (the
train launcher's log folder; rl_zoo3's default folder would try to download from the Hugging Face hub),
``--no-render`` (rl_zoo3's on-screen ``"human"`` rendering would pace every step; record an mp4 with
``python -m sb3_hmcd.record_video`` instead), and ``star_ris_uvaa`` is added to ``--gym-packages``.

Example: ``python -m sb3_hmcd.enjoy --algo hmcd -f logs --exp-id 1 -n 200``.

Viewer episodes on request: ``--env-kwargs record_episodes:"'episodes'"`` makes the env
(``StarRisUvaa-v0``'s ``record_episodes`` constructor keyword) save every episode that ``enjoy`` runs as
``episodes/episode_<index>.npz``; ``python -m star_ris_uvaa.view episodes/episode_0000.npz`` writes its
interactive 3D viewer page. (This package does not import the simulator: the recording is the env's.)

A model that does not fit the env (trained with another ``n_uavs``, say) stops ``enjoy`` right after loading,
with an error naming the model file, both observation and action shapes and, where the model and the env
publish ``n_agents``, both agent counts: the check SB3 makes when a model is loaded with ``env=`` (as
``record_video`` and ``train -i`` load it), which rl_zoo3's ``enjoy`` skips.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from stable_baselines3.common.utils import check_for_correct_spaces
from stable_baselines3.common.vec_env import VecEnv

from . import zoo
from .zoo_cli import DEFAULT_ALGO, DEFAULT_ENV, DEFAULT_LOG_FOLDER, patched_argv, read_options, with_env_package

__all__ = ["DEFAULT_LOG_FOLDER", "check_model_fits_env", "main", "prepare_argv"]


def prepare_argv(argv: Sequence[str]) -> list[str]:
    """The rl_zoo3 ``enjoy`` arguments for ``argv`` (defaults first, so the user's flags win)."""
    args = list(argv)
    known = read_options(args, (("--gym-packages",), {"nargs": "+", "default": None}))
    defaults = ["--algo", DEFAULT_ALGO, "--env", DEFAULT_ENV, "-f", DEFAULT_LOG_FOLDER, "--no-render"]
    return with_env_package(defaults + args, known.gym_packages)


def _env_agents(env: VecEnv) -> int | None:
    """The env's ``n_agents`` attribute (a multi-agent env's learner-facing count), or None without one."""
    try:
        value = env.get_attr("n_agents", indices=[0])[0]
    except AttributeError:
        return None
    return value if isinstance(value, int) else None


def check_model_fits_env(model_path: str | Path, model: Any, env: VecEnv) -> None:
    """Refuse a loaded model whose spaces are not the env's (SB3's ``check_for_correct_spaces``).

    :param model_path: the model file, for the message.
    :param model: the loaded algorithm (its ``observation_space``, ``action_space`` and, if any, ``n_agents``).
    :param env: the env that ``enjoy`` runs it on.
    :raises ValueError: naming the file, both shapes of each space and both agent counts when they differ.
    """
    try:
        check_for_correct_spaces(env, model.observation_space, model.action_space)
    except ValueError as error:
        sizes = (
            f"the model takes observations of shape {model.observation_space.shape} and gives actions of shape "
            f"{model.action_space.shape}, the env gives observations of shape {env.observation_space.shape} and "
            f"takes actions of shape {env.action_space.shape}"
        )
        model_agents, env_agents = getattr(model, "n_agents", None), _env_agents(env)
        hint = ""
        if model_agents is not None and env_agents is not None and model_agents != env_agents:
            hint = (
                f"; the model has {model_agents} agents and the env {env_agents}: run it with the n_uavs it was "
                f"trained with (--env-kwargs n_uavs:{model_agents})"
            )
        raise ValueError(f"{model_path}: the model does not fit the env: {sizes}{hint} ({error})") from error


class _CheckedLoad:
    """Stands in for an algorithm class in rl_zoo3's ``enjoy``: its ``load`` checks the model against the env."""

    def __init__(self, algorithm: Any, envs: list[VecEnv]) -> None:
        self.algorithm, self.envs = algorithm, envs

    def load(self, path: str, *args: Any, **kwargs: Any) -> Any:
        model = self.algorithm.load(path, *args, **kwargs)
        if self.envs:
            check_model_fits_env(path, model, self.envs[-1])
        return model


@contextlib.contextmanager
def _models_checked_against_env(module: ModuleType) -> Iterator[None]:
    """Within: ``module`` (``rl_zoo3.enjoy``) remembers the env it creates and checks each model it loads."""
    create, algorithms = module.create_test_env, module.ALGOS
    envs: list[VecEnv] = []

    def create_test_env(*args: Any, **kwargs: Any) -> VecEnv:
        envs.append(create(*args, **kwargs))
        return envs[-1]

    module.create_test_env = create_test_env  # type: ignore[attr-defined]
    module.ALGOS = {name: _CheckedLoad(cls, envs) for name, cls in algorithms.items()}  # type: ignore[attr-defined]
    try:
        yield
    finally:
        module.create_test_env, module.ALGOS = create, algorithms  # type: ignore[attr-defined]


def main(argv: Sequence[str] | None = None) -> None:
    """Run a trained agent through rl_zoo3's ``enjoy()``.

    :param argv: command-line arguments without the program name; default ``sys.argv[1:]``.
    :raises ValueError: when the model does not fit the env (:func:`check_model_fits_env`).
    """
    args = prepare_argv(sys.argv[1:] if argv is None else argv)
    zoo.register()
    import rl_zoo3.enjoy

    with patched_argv(["hmcd-enjoy", *args]), _models_checked_against_env(rl_zoo3.enjoy):
        rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
