"""SAL's policy: independent per-agent critics ``Q_m(o_m, a_m)`` on local observations."""

from __future__ import annotations

import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_hmcd.common.critics import MultiAgentCritic
from sb3_hmcd.common.policies import MultiAgentPolicy
from sb3_hmcd.common.torch_layers import BatchedSequential, create_batched_mlp

__all__ = ["LocalCritic", "SALPolicy"]


class LocalCritic(MultiAgentCritic):
    """
    Independent critics ``Q_m(o_m, a_m)`` of SAL: agent ``m``'s critic sees only its local observation
    and its own action (no centralised training).

    :param local_obs_indices: ``(N, L)`` indices of each agent's local observation in the state.
    """

    def __init__(self, *args, local_obs_indices: list[list[int]], **kwargs) -> None:
        super().__init__(*args, **kwargs)
        indices = self._checked_local_obs_indices(local_obs_indices)
        self.local_obs_indices: th.Tensor
        self.register_buffer("local_obs_indices", indices, persistent=False)
        self.q_net = BatchedSequential(
            *create_batched_mlp(
                self.n_members, indices.shape[1] + self.agent_action_dim, 1, self.net_arch, self.activation_fn
            )
        )

    def forward(
        self, obs: th.Tensor, actions: th.Tensor, own_actions: th.Tensor | None = None
    ) -> tuple[th.Tensor, ...]:
        local = self._local_per_member(self._features(obs), self.local_obs_indices)
        own = self._own_per_member(actions if own_actions is None else own_actions)
        return self._split_members(self.q_net.forward_concat([local, own]))


class SALPolicy(MultiAgentPolicy):
    """
    SAL's actor-critic policy: per-agent actors and independent :class:`LocalCritic` critics, each on
    its agent's local observation (the layout must describe the observation blocks). Takes
    :class:`~sb3_hmcd.common.policies.MultiAgentPolicy`'s parameters (SAL sets
    ``local_observations=True`` for the actors too).
    """

    critic_class = LocalCritic

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentCritic:  # type: ignore[override]
        return self._make_critic(LocalCritic, features_extractor, local_obs_indices=self.local_obs_indices())
