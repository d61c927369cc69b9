"""The per-agent critics' base class and the centralised MLP critics, batched over agents and twins.

Every multi-agent critic holds ``n_critics`` twin sets of ``N`` per-agent Q-functions, ``K = n_critics * N``
members in all (member ``k = c * N + m`` is twin ``c`` of agent ``m``), evaluated together by
:class:`~sb3_hmcd.common.torch_layers.BatchedLinear` layers. ``forward(obs, actions, own_actions)``
returns ``n_critics`` tensors of shape ``(batch, N)`` whose column ``m`` is ``Q_m(s, a_hat^(m))``:
the joint action ``actions`` with agent ``m``'s block replaced by ``own_actions`` (paper eq. 25,
"the other agents' actions taken from the buffer"). Without ``own_actions`` it is ``Q_m(s, a)``.

The critics of one algorithm live in its folder (HMCD's attention critic in :mod:`sb3_hmcd.hmcd.policies`,
SAL's local critics in :mod:`sb3_hmcd.sal.policies`).
"""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_hmcd.common.torch_layers import BatchedSequential, create_batched_mlp

__all__ = ["CentralisedCritic", "MultiAgentCritic"]


class MultiAgentCritic(BaseModel):
    """
    Base class: ``n_critics`` twin critics for each of ``n_agents`` agents.

    :param observation_space: Global state space.
    :param action_space: Joint action space (agent-major).
    :param net_arch: Hidden layer sizes of each per-agent critic.
    :param features_extractor: Network that flattens the observation.
    :param features_dim: Size of the extracted features.
    :param activation_fn: Activation function.
    :param normalize_images: Whether to normalise images (unused for flat states).
    :param n_critics: Number of twin critics per agent (2 for SAC's clipped double Q, 1 for MADDPG).
    :param share_features_extractor: Whether the features extractor is shared with the actor (then it
        gets no gradient from the critic loss).
    :param n_agents: Number of agents ``N``.
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = True,
        n_agents: int = 1,
    ):
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
        )
        action_dim = get_action_dim(self.action_space)
        if n_critics < 1:
            raise ValueError(f"`n_critics` must be >= 1, got {n_critics}.")
        if n_agents < 1 or action_dim % n_agents != 0:
            raise ValueError(f"`n_agents`={n_agents} does not divide the joint action dimension {action_dim}.")
        self.net_arch = net_arch
        self.features_dim = features_dim
        self.activation_fn = activation_fn
        self.share_features_extractor = share_features_extractor
        self.n_critics = n_critics
        self.n_agents = n_agents
        self.agent_action_dim = action_dim // n_agents
        self.n_members = n_critics * n_agents
        # own_mask[k, 0, n, 0] is True when member k belongs to agent n.
        own = th.eye(n_agents, dtype=th.bool).repeat(n_critics, 1).reshape(self.n_members, 1, n_agents, 1)
        self.own_mask: th.Tensor
        self.register_buffer("own_mask", own, persistent=False)

    def _features(self, obs: th.Tensor) -> th.Tensor:
        with th.set_grad_enabled(not self.share_features_extractor):
            return self.extract_features(obs, self.features_extractor)  # type: ignore[return-value]

    def _agent_blocks(self, actions: th.Tensor) -> th.Tensor:
        """``(B, N * d)`` -> ``(B, N, d)``."""
        return actions.reshape(actions.shape[0], self.n_agents, self.agent_action_dim)

    def _own_per_member(self, actions: th.Tensor) -> th.Tensor:
        """Each member's own agent's action block: ``(B, N * d)`` -> ``(K, B, d)``."""
        per_agent = self._agent_blocks(actions).transpose(0, 1)
        return per_agent.repeat(self.n_critics, 1, 1)

    def _checked_local_obs_indices(self, local_obs_indices: list[list[int]]) -> th.Tensor:
        """``local_obs_indices`` as a tensor of shape ``(N, L)``; ``ValueError`` for another shape."""
        indices = th.as_tensor(local_obs_indices, dtype=th.long)
        if indices.ndim != 2 or indices.shape[0] != self.n_agents:
            raise ValueError(f"`local_obs_indices` must have shape (n_agents, L), got {tuple(indices.shape)}.")
        return indices

    def _local_per_member(self, features: th.Tensor, local_obs_indices: th.Tensor) -> th.Tensor:
        """Each member's own agent's local observation: ``(B, S)`` -> ``(K, B, L)`` for indices ``(N, L)``."""
        batch = features.shape[0]
        local = features[:, local_obs_indices.reshape(-1)].reshape(batch, self.n_agents, -1)
        return local.transpose(0, 1).repeat(self.n_critics, 1, 1)

    def _split_members(self, q_values: th.Tensor) -> tuple[th.Tensor, ...]:
        """``(K, B, 1)`` -> ``n_critics`` tensors of shape ``(B, N)``."""
        per_critic = q_values.reshape(self.n_critics, self.n_agents, -1).transpose(1, 2)
        return tuple(per_critic.unbind(0))

    def forward(
        self, obs: th.Tensor, actions: th.Tensor, own_actions: th.Tensor | None = None
    ) -> tuple[th.Tensor, ...]:
        """
        :param obs: Global states, shape ``(B, S)``.
        :param actions: Joint actions (from the buffer), shape ``(B, N * d)``.
        :param own_actions: Joint actions whose block ``m`` replaces agent ``m``'s block in the input of
            agent ``m``'s critic (the actor's fresh actions in eq. 25), or ``None``.
        :return: ``n_critics`` tensors of shape ``(B, N)``.
        """
        raise NotImplementedError

    def log_values(self) -> dict[str, th.Tensor]:
        """
        Extra training statistics of the latest forward pass, logged by the algorithm as
        ``train/<name>`` (averaged over the gradient steps of an update; a tensor of shape ``(N,)`` is
        also logged per agent as ``train/<name>_uav_<m>``).

        :return: Name -> detached tensor; empty here, a critic with something to report overrides it.
        """
        return {}


class CentralisedCritic(MultiAgentCritic):
    """
    Centralised MLP critics ``Q_m(s, a)`` of MASAC and MADDPG: each agent's critic sees the global state
    and the joint action (CTDE, paper Sec. V-C-1 and VI-A).
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        action_dim = self.n_agents * self.agent_action_dim
        self.q_net = BatchedSequential(
            *create_batched_mlp(self.n_members, self.features_dim + action_dim, 1, self.net_arch, self.activation_fn)
        )

    def forward(
        self, obs: th.Tensor, actions: th.Tensor, own_actions: th.Tensor | None = None
    ) -> tuple[th.Tensor, ...]:
        features = self._features(obs)
        batch = features.shape[0]
        if own_actions is None:
            joint = actions.unsqueeze(0).expand(self.n_members, batch, actions.shape[1])
        else:
            mixed = th.where(self.own_mask, self._agent_blocks(own_actions), self._agent_blocks(actions))
            joint = mixed.reshape(self.n_members, batch, -1)
        states = features.unsqueeze(0).expand(self.n_members, batch, features.shape[1])
        return self._split_members(self.q_net.forward_concat([states, joint]))
