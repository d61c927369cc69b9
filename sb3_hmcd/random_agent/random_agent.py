"""Random baseline: uniform joint actions behind the Stable-Baselines3 interface (paper Sec. VI-A)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, PyTorchObs, Schedule

from sb3_hmcd.common.run_names import RunNamedAfterClass

__all__ = ["RandomAgent", "RandomPolicy"]


class RandomPolicy(BasePolicy):
    """
    Policy that draws every action uniformly from the (bounded) action space, whatever the observation.

    Actions are drawn in [-1, 1] with the torch generator of the policy's device (seeded by the
    algorithm's ``seed``) and rescaled to the space's bounds by :meth:`BasePolicy.predict`.
    ``deterministic`` has no effect: the random baseline is random at evaluation time too.

    :param observation_space: Observation space.
    :param action_space: Bounded ``Box`` action space.
    :param lr_schedule: Unused (there is nothing to learn); kept for the SB3 policy signature.
    :param kwargs: Further :class:`~stable_baselines3.common.policies.BasePolicy` parameters.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule | None = None,
        **kwargs: Any,
    ):
        if not isinstance(action_space, spaces.Box) or not action_space.is_bounded():
            raise ValueError(f"RandomAgent needs a bounded Box action space, got {action_space}.")
        super().__init__(observation_space, action_space, squash_output=True, **kwargs)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        assert isinstance(observation, th.Tensor)
        shape = (observation.shape[0], *self.action_space.shape)  # type: ignore[misc]
        return th.rand(shape, device=self.device) * 2.0 - 1.0

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic)


class RandomAgent(RunNamedAfterClass, OffPolicyAlgorithm):
    """
    The paper's random baseline: each UAV acts uniformly at random at every step.

    It behaves like any other algorithm of this package: ``learn`` steps the environment and calls
    the callbacks (so ``EvalCallback`` and rl-zoo's loop work) without updating anything, ``predict``
    returns uniform joint actions, ``save`` / ``load`` round-trip.

    :param policy: ``"MlpPolicy"`` (a :class:`RandomPolicy`).
    :param env: The environment.
    :param buffer_size: Size of the (unused) replay buffer; SB3's off-policy loop stores every
        transition, one slot is enough.
    :param learning_starts: Unused; no learning ever happens.
    :param train_freq: How many steps each rollout of ``learn`` collects.
    :param stats_window_size: Window of the rollout statistics.
    :param tensorboard_log: Tensorboard log folder.
    :param policy_kwargs: Keyword arguments of the policy.
    :param verbose: Verbosity level.
    :param seed: Seed of the pseudo-random generators (and so of the actions).
    :param device: Torch device.
    :param _init_setup_model: Whether to build the policy at construction.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": RandomPolicy}
    policy: RandomPolicy

    def __init__(
        self,
        policy: str | type[RandomPolicy],
        env: GymEnv | str,
        buffer_size: int = 1,
        learning_starts: int = 0,
        train_freq: int | tuple[int, str] = 1,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        super().__init__(
            policy,
            env,
            learning_rate=0.0,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            train_freq=train_freq,
            gradient_steps=0,
            policy_kwargs=policy_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            support_multi_env=True,
            seed=seed,
            sde_support=False,
            supported_action_spaces=(spaces.Box,),
        )
        if _init_setup_model:
            self._setup_model()

    def _sample_action(
        self, learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # Always the policy's uniform draw (no separate warm-up distribution).
        return super()._sample_action(0, action_noise, n_envs)

    def train(self, gradient_steps: int, batch_size: int) -> None:
        """Nothing to learn."""
