"""Per-agent critics, batched over agents and twin critics.

Every critic here holds ``n_critics`` twin sets of ``N`` per-agent Q-functions, ``K = n_critics * N``
members in all (member ``k = c * N + m`` is twin ``c`` of agent ``m``), evaluated together by
:class:`~sb3_hmcd.common.torch_layers.BatchedLinear` layers. ``forward(obs, actions, own_actions)``
returns ``n_critics`` tensors of shape ``(batch, N)`` whose column ``m`` is ``Q_m(s, a_hat^(m))``:
the joint action ``actions`` with agent ``m``'s block replaced by ``own_actions`` (paper eq. 25,
"the other agents' actions taken from the buffer"). Without ``own_actions`` it is ``Q_m(s, a)``.
"""

from __future__ import annotations

import math

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_hmcd.common.autograd_ops import masked_attention_mix, shared_input_products
from sb3_hmcd.common.torch_layers import (
    BatchedLinear,
    BatchedSequential,
    create_batched_mlp,
    is_fusable_relu,
    make_activation,
    run_layers,
)

__all__ = ["AttentionCritic", "CentralisedCritic", "LocalCritic", "MultiAgentCritic"]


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


class LocalCritic(MultiAgentCritic):
    """
    Independent critics ``Q_m(o_m, a_m)`` of SAL: agent ``m``'s critic sees only its local observation
    and its own action (no centralised training).

    :param local_obs_indices: ``(N, L)`` indices of each agent's local observation in the state.
    """

    def __init__(self, *args, local_obs_indices: list[list[int]], **kwargs) -> None:
        super().__init__(*args, **kwargs)
        indices = th.as_tensor(local_obs_indices, dtype=th.long)
        if indices.ndim != 2 or indices.shape[0] != self.n_agents:
            raise ValueError(f"`local_obs_indices` must have shape (n_agents, L), got {tuple(indices.shape)}.")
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
        features = self._features(obs)
        batch = features.shape[0]
        local = features[:, self.local_obs_indices.reshape(-1)].reshape(batch, self.n_agents, -1)
        local = local.transpose(0, 1).repeat(self.n_critics, 1, 1)
        own = self._own_per_member(actions if own_actions is None else own_actions)
        return self._split_members(self.q_net.forward_concat([local, own]))


class AttentionCritic(MultiAgentCritic):
    """
    Collaboration-aware self-attention critics of HMCD (paper eqs. 27-28).

    For agent ``m`` (and each twin critic)::

        h_m = g_m(s, a_m)                            # one layer
        q_m = h_m W_q,   k_n = a_n W_k,   v_n = a_n W_v
        x_m = sum_{n != m} softmax_n(q_m k_n^T / sqrt(d_k)) v_n
        Q_m(s, a) = f_m(h_m, x_m)                    # two layers for net_arch = [g_dim, f_dim]

    ``g_m`` and ``f_m`` are per-agent; ``W_q``, ``W_k``, ``W_v`` are shared by the agents (one set per
    twin critic), so the critic treats agents alike up to their own ``g_m`` and ``f_m``. With a single
    agent there is no other agent to attend to and ``x_m = 0``. In eq. 25 the query comes from the
    actor's fresh action of agent ``m`` while keys and values come from the buffer actions of the
    others, which is what ``forward(obs, actions, own_actions)`` computes.

    ``forward`` evaluates eq. 28 through the ``d``-entry action space (:meth:`score_map`, and
    ``x_m W_f,x = (sum_n w_mn a_n) W_v W_f,x``), the same function with fewer FLOPs and passes since
    ``d`` = 4 is much smaller than ``d_k``; :meth:`attend` forms ``x_m`` itself.

    :param attention_dim: Size ``d_k`` of queries, keys and values.
    """

    def __init__(self, *args, attention_dim: int = 64, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        if len(self.net_arch) < 1:
            raise ValueError("The attention critic needs net_arch = [g_dim, f_dim, ...] (at least g's width).")
        if attention_dim < 1:
            raise ValueError(f"`attention_dim` must be >= 1, got {attention_dim}.")
        g_dim, f_arch = self.net_arch[0], self.net_arch[1:] or self.net_arch[:1]
        self.attention_dim = attention_dim
        self.g = BatchedSequential(
            BatchedLinear(self.n_members, self.features_dim + self.agent_action_dim, g_dim),
            make_activation(self.activation_fn),
        )
        self.query = BatchedLinear(self.n_critics, g_dim, attention_dim, bias=False)
        self.key = BatchedLinear(self.n_critics, self.agent_action_dim, attention_dim, bias=False)
        self.value = BatchedLinear(self.n_critics, self.agent_action_dim, attention_dim, bias=False)
        # First layer of f acts on the concatenation [h_m, x_m], kept as two weight blocks.
        self.f_in = BatchedLinear(self.n_members, g_dim, f_arch[0])
        self.f_in_attention = BatchedLinear(self.n_members, attention_dim, f_arch[0], bias=False)
        self.f_out = BatchedSequential(
            make_activation(self.activation_fn),
            *create_batched_mlp(self.n_members, f_arch[0], 1, f_arch[1:], self.activation_fn),
        )
        self.self_mask: th.Tensor  # True on (m, m): an agent does not attend to itself
        self.register_buffer("self_mask", th.eye(self.n_agents, dtype=th.bool), persistent=False)
        #: Attention weights of the latest forward pass, ``(n_critics, B, N, N)`` (detached), or ``None``.
        self.latest_attention: th.Tensor | None = None

    def score_map(self) -> th.Tensor:
        """
        ``W_q W_k^T / sqrt(d_k)`` of each twin critic, shape ``(n_critics, g_dim, d)``.

        The scores of eq. 28 are ``q_m k_n^T / sqrt(d_k) = (h_m W_q W_k^T / sqrt(d_k)) a_n^T``: through
        this map (``d`` = one agent's action size, 4 here, much smaller than ``d_k``) they need no
        ``(B, N, d_k)`` queries and keys.
        """
        return th.bmm(self.query.weight, self.key.weight.transpose(1, 2)) / math.sqrt(self.attention_dim)

    def mixed_actions(self, hidden: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """
        Attention-weighted average of the other agents' actions, ``abar_m = sum_{n != m} w_mn a_n``.

        :param hidden: ``g_m(s, a_m)`` for every member, shape ``(K, B, g_dim)``.
        :param actions: Joint actions the keys and values are computed from, shape ``(B, N * d)``.
        :return: The averages for every member, shape ``(K, B, d)``; the weights ``w_mn`` are kept in
            :attr:`latest_attention`.
        """
        projected = th.bmm(hidden.reshape(self.n_critics, -1, hidden.shape[2]), self.score_map())
        return self._mix(projected, actions)

    def _mix(self, projected: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``abar_m`` from the queries mapped into the action space, ``(n_critics, N * B, d)``."""
        mixed, weights = masked_attention_mix(projected, actions, self.self_mask)
        batch = actions.shape[0]
        self.latest_attention = (
            weights.detach().view(batch, self.n_critics, self.n_agents, self.n_agents).transpose(0, 1)
        )
        return mixed

    def attend(self, hidden: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """
        Attention summary ``x_m`` of the other agents' actions (eq. 28).

        ``x_m = sum_{n != m} w_mn a_n W_v = (sum_{n != m} w_mn a_n) W_v``; :meth:`forward` folds ``W_v``
        into the first layer of ``f`` instead of forming ``x_m``.

        :param hidden: ``g_m(s, a_m)`` for every member, shape ``(K, B, g_dim)``.
        :param actions: Joint actions the keys and values are computed from, shape ``(B, N * d)``.
        :return: ``x_m`` for every member, shape ``(K, B, attention_dim)``.
        """
        batch = actions.shape[0]
        if self.n_agents == 1:
            self.latest_attention = None
            return hidden.new_zeros(self.n_members, batch, self.attention_dim)
        mixed = self.mixed_actions(hidden, actions).reshape(self.n_critics, self.n_agents * batch, -1)
        return th.bmm(mixed, self.value.weight).reshape(self.n_members, batch, self.attention_dim)

    def forward(
        self, obs: th.Tensor, actions: th.Tensor, own_actions: th.Tensor | None = None
    ) -> tuple[th.Tensor, ...]:
        features = self._features(obs)
        batch = features.shape[0]
        own = self._own_per_member(actions if own_actions is None else own_actions)
        states = features.unsqueeze(0).expand(self.n_members, batch, features.shape[1])
        g_layer, g_activation = self.g
        assert isinstance(g_layer, BatchedLinear)
        g_pre_activation = g_layer.forward_concat([states, own])
        if self.n_agents == 1:
            self.latest_attention = None
            return self._split_members(self.f_out(run_layers([g_activation, self.f_in], g_pre_activation)))
        # g's ReLU runs inside shared_input_products (its backward pass in place), other activations here.
        fused_relu = is_fusable_relu(g_activation)
        hidden = g_pre_activation if fused_relu else g_activation(g_pre_activation)
        # [h_m, x_m] W_f + b_f = h_m W_f,h + [abar_m, 1] [W_v W_f,x; b_f] for the mixed actions abar_m
        # (x_m = abar_m W_v): the attention enters through a (d + 1, f) product per member instead
        # of x_m itself. Accumulated in place into the first product (a fresh tensor that f_in's
        # backward does not need).
        value_weight = self.value.weight.repeat_interleave(self.n_agents, dim=0)  # (K, d, d_k)
        assert self.f_in.bias is not None
        mixed_weight = th.cat([th.bmm(value_weight, self.f_in_attention.weight), self.f_in.bias], dim=1)
        pre_activation, projected = shared_input_products(
            hidden, self.f_in.weight, self.score_map(), relu_input=fused_relu
        )
        ones = hidden.new_ones(1, 1, 1).expand(self.n_members, batch, 1)
        mixed = th.cat([self._mix(projected, actions), ones], dim=2)
        pre_activation = pre_activation.baddbmm_(mixed, mixed_weight)
        return self._split_members(self.f_out(pre_activation))

    def attention_entropy(self) -> th.Tensor | None:
        """Mean entropy (nats) of the latest attention distributions over the other agents."""
        if self.latest_attention is None:
            return None
        weights = self.latest_attention
        return -(weights * th.log(weights.clamp_min(1e-12))).sum(-1).mean()
