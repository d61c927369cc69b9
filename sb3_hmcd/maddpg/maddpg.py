"""MADDPG baseline (Lowe et al. 2017; paper Sec. VI-A)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.type_aliases import GymEnv

from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.common.policies import MultiAgentPolicy

__all__ = ["MADDPG"]


class MADDPG(MultiAgentSAC):
    """
    Multi-agent DDPG: deterministic per-UAV actors ``mu_m(s)``, one centralised critic ``Q_m(s, a)``
    per UAV, target actors and critics with soft updates (eq. 26), and Gaussian exploration noise of
    standard deviation 0.01 on the normalised actions (paper Sec. VI-A).

    The update is :class:`MultiAgentSAC`'s without entropy terms: ``y_m = r^m + gamma (1 - d)
    Qbar_m(s', mubar(s'))`` and the actor loss ``-Q_m(s, a_hat^(m))`` with the other agents' actions
    from the buffer. Takes every parameter of :class:`MultiAgentSAC` except the entropy ones, plus:

    :param policy: The policy model (``"MlpPolicy"``).
    :param env: The environment.
    :param exploration_std: Standard deviation of the Gaussian exploration noise on the normalised
        actions, used when ``action_noise`` is ``None`` (0 for none).
    :param kwargs: Further :class:`MultiAgentSAC` parameters (``policy_kwargs["n_critics"]``
        defaults to 1).
    """

    deterministic_actor = True

    def __init__(
        self,
        policy: str | type[MultiAgentPolicy],
        env: GymEnv | str,
        exploration_std: float = 0.01,
        **kwargs: Any,
    ):
        for key in ("ent_coef", "target_entropy"):
            if key in kwargs:
                raise ValueError(f"MADDPG has deterministic actors and no `{key}`.")
        self.exploration_std = exploration_std
        super().__init__(policy, env, ent_coef=0.0, **kwargs)

    def _setup_model(self) -> None:
        if not self.exploration_std >= 0.0:
            raise ValueError(f"`exploration_std` must be >= 0, got {self.exploration_std}.")
        self.policy_kwargs.setdefault("n_critics", 1)
        super()._setup_model()
        if self.action_noise is None and self.exploration_std > 0.0:
            action_dim = get_action_dim(self.action_space)
            self.action_noise = NormalActionNoise(np.zeros(action_dim), self.exploration_std * np.ones(action_dim))
