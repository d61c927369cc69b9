"""MADDPG baseline (Lowe et al. 2017; paper Sec. VI-A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv

from sb3_hmcd.common.hyperparameters import MultiAgentSACHyperparameters
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.maddpg.policies import MADDPGPolicy

__all__ = ["MADDPG", "MADDPGHyperparameters"]


@dataclass(frozen=True)
class MADDPGHyperparameters(MultiAgentSACHyperparameters):
    """
    :class:`~sb3_hmcd.common.hyperparameters.MultiAgentSACHyperparameters` plus MADDPG's own keyword.

    :param exploration_std: Standard deviation of the exploration noise, >= 0.
    """

    exploration_std: float

    def check(self) -> None:
        if not self.exploration_std >= 0.0:
            raise ValueError(f"`exploration_std` must be >= 0, got {self.exploration_std}.")
        super().check()


class MADDPG(MultiAgentSAC):
    """
    Multi-agent deep deterministic policy gradient: deterministic per-UAV actors ``mu_m(s)``, one
    centralised critic ``Q_m(s, a)`` per UAV, target actors and critics with soft updates (eq. 26), and
    Gaussian exploration noise of standard deviation 0.01 on the normalised actions (paper Sec. VI-A).

    One gradient step, for all UAVs at once:

    - target: ``y_m = r^m + gamma (1 - d) Qbar_m(s', mubar(s'))`` with the target actors ``mubar``;
    - critic loss: ``1/2 E[(Q_m(s, a) - y_m)^2]``;
    - actor loss: ``-E[Q_m(s, a_hat^(m))]``, ``a_hat^(m)`` the buffer's joint action with UAV ``m``'s
      block replaced by ``mu_m(s)`` (the other UAVs' actions from the buffer).

    There is no entropy term, temperature or log-probability. The off-policy loop, the replay buffer
    and the batched per-agent update are the ones the soft actor-critic learners share
    (:class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`): with deterministic actors
    (:class:`~sb3_hmcd.maddpg.policies.MADDPGPolicy`) that update reduces to the one above. Takes every
    parameter of that class except ``ent_coef`` and ``target_entropy``, plus:

    :param policy: The policy model (``"MlpPolicy"``: :class:`~sb3_hmcd.maddpg.policies.MADDPGPolicy`).
    :param env: The environment.
    :param exploration_std: Standard deviation of the Gaussian exploration noise on the normalised
        actions, used when ``action_noise`` is ``None`` (0 for none).
    :param kwargs: Further :class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC` parameters
        (``policy_kwargs["n_critics"]`` defaults to 1: one critic per UAV, no twin).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MADDPGPolicy}  # type: ignore[assignment]
    policy: MADDPGPolicy  # type: ignore[assignment]
    hyperparameter_class: ClassVar[type[MultiAgentSACHyperparameters]] = MADDPGHyperparameters

    def __init__(
        self,
        policy: str | type[MADDPGPolicy],
        env: GymEnv | str,
        exploration_std: float = 0.01,
        **kwargs: Any,
    ):
        for key in ("ent_coef", "target_entropy"):
            if key in kwargs:
                raise ValueError(f"MADDPG has deterministic actors and no `{key}`.")
        self.exploration_std = exploration_std
        # The shared core's temperature, unused: deterministic actors give no log-probability.
        super().__init__(policy, env, ent_coef=0.0, **kwargs)

    def _setup_model(self) -> None:
        self.policy_kwargs.setdefault("n_critics", 1)
        super()._setup_model()
        if self.action_noise is None and self.exploration_std > 0.0:
            action_dim = get_action_dim(self.action_space)
            self.action_noise = NormalActionNoise(np.zeros(action_dim), self.exploration_std * np.ones(action_dim))
