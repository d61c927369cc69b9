"""HMCD's policy: per-agent actors with collaboration-aware self-attention critics (paper eqs. 27-28)."""

from __future__ import annotations

import math
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_hmcd.common.critics import MultiAgentCritic
from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.policies import MultiAgentPolicy
from sb3_hmcd.common.torch_layers import (
    BatchedLinear,
    BatchedSequential,
    create_batched_mlp,
    is_fusable_relu,
    make_activation,
    run_layers,
)
from sb3_hmcd.hmcd.attention_ops import masked_attention_mix, shared_input_products

__all__ = ["AttentionCritic", "HMCDPolicy"]


class AttentionCritic(MultiAgentCritic):
    """
    Collaboration-aware self-attention critics of HMCD (paper eqs. 27-28).

    For agent ``m`` (and each twin critic)::

        h_m = g_m(s, a_m)                            # one layer (g_m(o_m, a_m) with local_obs_indices)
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
    :param local_obs_indices: ``(N, L)`` indices of each agent's local observation ``o_m`` in the state: ``g_m``
        then encodes ``(o_m, a_m)`` instead of ``(s, a_m)`` (``critic_observation="local"`` of
        :class:`HMCDPolicy`); ``None`` is eq. 27 as written.
    """

    def __init__(
        self, *args, attention_dim: int = 64, local_obs_indices: list[list[int]] | None = None, **kwargs
    ) -> None:
        super().__init__(*args, **kwargs)
        indices, state_dim = None, self.features_dim
        if local_obs_indices is not None:
            indices = self._checked_local_obs_indices(local_obs_indices)
            state_dim = indices.shape[1]
        self.local_obs_indices: th.Tensor | None
        self.register_buffer("local_obs_indices", indices, persistent=False)
        if len(self.net_arch) < 1:
            raise ValueError("The attention critic needs net_arch = [g_dim, f_dim, ...] (at least g's width).")
        if attention_dim < 1:
            raise ValueError(f"`attention_dim` must be >= 1, got {attention_dim}.")
        g_dim, f_arch = self.net_arch[0], self.net_arch[1:] or self.net_arch[:1]
        self.attention_dim = attention_dim
        self.g = BatchedSequential(
            BatchedLinear(self.n_members, state_dim + self.agent_action_dim, g_dim),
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
        if self.local_obs_indices is None:
            states = features.unsqueeze(0).expand(self.n_members, batch, features.shape[1])
        else:
            states = self._local_per_member(features, self.local_obs_indices)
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
        # Under autocast (update_precision="bfloat16") the products around come in bfloat16; the sum stays in
        # the first product's dtype (`.to` is a no-op in float32).
        pre_activation = pre_activation.baddbmm_(mixed.to(pre_activation.dtype), mixed_weight.to(pre_activation.dtype))
        return self._split_members(self.f_out(pre_activation))

    def attention_entropy(self) -> th.Tensor | None:
        """Mean entropy (nats) of the latest attention distributions over the other agents."""
        if self.latest_attention is None:
            return None
        weights = self.latest_attention
        return -(weights * th.log(weights.clamp_min(1e-12))).sum(-1).mean()

    def log_values(self) -> dict[str, th.Tensor]:
        """``attention_entropy`` of the latest forward pass (none with a single agent)."""
        entropy = self.attention_entropy()
        return {} if entropy is None else {"attention_entropy": entropy}


class HMCDPolicy(MultiAgentPolicy):
    """
    HMCD's actor-critic policy: per-agent actors with :class:`AttentionCritic` critics. Takes
    :class:`~sb3_hmcd.common.policies.MultiAgentPolicy`'s parameters, plus:

    :param attention: Use the attention critic (eqs. 27-28); ``False`` builds the centralised MLP
        critics of :class:`~sb3_hmcd.common.policies.MultiAgentPolicy` (HMCD's ablation).
    :param attention_dim: Size ``d_k`` of queries, keys and values of the attention critic (eq. 28).
        The paper does not state it (its complexity analysis reads as ``d_k`` = the hidden width);
        64 is this package's choice (docs/performance.md compares the critics' cost).
    :param critic_observation: What each critic's encoder ``g_m`` of eq. 27 sees besides ``a_m``: ``"global"``
        (the state ``s`` of eq. 18, as written) or ``"local"`` (the UAV's own position and the users, as SAL's
        critics; the other agents still enter through the attention over their actions, eq. 28). Needs the
        observation layout.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        use_sde: bool = False,
        log_std_init: float = -3,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        layout: AgentLayout | None = None,
        local_observations: bool = False,
        target_actor: bool = False,
        zero_action_init: bool = False,
        attention: bool = True,
        attention_dim: int = 64,
        critic_observation: str = "global",
    ):
        # Needed by ``make_critic``, which the parent constructor calls.
        if critic_observation not in CRITIC_OBSERVATIONS:
            raise ValueError(
                f"`critic_observation` must be one of {list(CRITIC_OBSERVATIONS)}, got {critic_observation!r}."
            )
        if critic_observation == "local" and not attention:
            raise ValueError("`critic_observation='local'` needs the attention critic (`attention=True`).")
        self.attention = attention
        self.attention_dim = attention_dim
        self.critic_observation = critic_observation
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            use_sde=use_sde,
            log_std_init=log_std_init,
            use_expln=use_expln,
            clip_mean=clip_mean,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
            layout=layout,
            local_observations=local_observations,
            target_actor=target_actor,
            zero_action_init=zero_action_init,
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            attention=self.attention, attention_dim=self.attention_dim, critic_observation=self.critic_observation
        )
        return data

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentCritic:  # type: ignore[override]
        if not self.attention:
            return super().make_critic(features_extractor)
        local = self.local_obs_indices() if self.critic_observation == "local" else None
        return self._make_critic(
            AttentionCritic, features_extractor, attention_dim=self.attention_dim, local_obs_indices=local
        )


#: Values of :class:`HMCDPolicy`'s ``critic_observation``.
CRITIC_OBSERVATIONS = ("global", "local")
