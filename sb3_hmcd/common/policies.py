"""Per-agent actors and the multi-agent actor-critic policy shared by the algorithms.

The stochastic actor subclasses Stable-Baselines3's SAC actor and only swaps its joint layers for
per-agent ones (paper eq. 22, ``pi_m(a_m | s)``), evaluated for all agents in one batched module.
It keeps SB3's squashed Gaussian, applied per agent so that log-probabilities come out per agent,
which the per-agent entropy coefficients need.

:class:`MultiAgentPolicy` builds these actors with the centralised MLP critics (MASAC). What differs
for one algorithm lives in its folder: HMCD's attention critic (:mod:`sb3_hmcd.hmcd.policies`), MADDPG's
deterministic actors (:mod:`sb3_hmcd.maddpg.policies`), SAL's local critics (:mod:`sb3_hmcd.sal.policies`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, cast

import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch import nn

from sb3_hmcd.common.autograd_ops import relu_linear
from sb3_hmcd.common.critics import CentralisedCritic, MultiAgentCritic
from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.torch_layers import (
    AgentInputs,
    BatchedLinear,
    BatchedSequential,
    MembersToBatch,
    create_batched_mlp,
    is_fusable_relu,
    run_layers,
)

__all__ = ["MultiAgentActor", "MultiAgentPolicy", "PerAgentActorMixin"]


def agent_inputs(
    n_agents: int, features_dim: int, local_obs_indices: list[list[int]] | None
) -> tuple[AgentInputs, int]:
    indices = None if local_obs_indices is None else th.as_tensor(local_obs_indices, dtype=th.long)
    if indices is not None and (indices.ndim != 2 or indices.shape[0] != n_agents):
        raise ValueError(f"`local_obs_indices` must have shape (n_agents, L), got {tuple(indices.shape)}.")
    return AgentInputs(n_agents, indices), features_dim if indices is None else int(indices.shape[1])


def _agent_action_dim(action_space: spaces.Box, n_agents: int) -> int:
    action_dim = get_action_dim(action_space)
    if n_agents < 1 or action_dim % n_agents != 0:
        raise ValueError(f"`n_agents`={n_agents} does not divide the joint action dimension {action_dim}.")
    return action_dim // n_agents


class PerAgentActorMixin(BasePolicy):
    """
    What the multi-agent actors add to SB3's actors: the agents and each one's input.

    Put it before the SB3 actor class in the bases. Its subclasses implement ``action_log_prob(obs)``:
    joint actions ``(B, N * d)`` and per-agent log-probabilities ``(B, N)``, or ``None`` for
    deterministic actors (the algorithm then has no entropy terms).
    """

    n_agents: int
    agent_action_dim: int
    local_obs_indices: list[list[int]] | None

    def _set_agents(
        self, action_space: spaces.Box, n_agents: int, features_dim: int, local_obs_indices: list[list[int]] | None
    ) -> tuple[AgentInputs, int]:
        self.n_agents = n_agents
        self.agent_action_dim = _agent_action_dim(action_space, n_agents)
        self.local_obs_indices = local_obs_indices
        return agent_inputs(n_agents, features_dim, local_obs_indices)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(n_agents=self.n_agents, local_obs_indices=self.local_obs_indices)
        return data

    def mean_head(self) -> BatchedLinear:
        """The per-agent layer whose output is the actors' mean (pre-squash) action."""
        raise NotImplementedError

    def zero_mean_head(self) -> None:
        """Set :meth:`mean_head`'s weights and bias to zero: every actor's deterministic action becomes 0, the
        centre of the normalised action box, for any input (a residual policy that starts as its base).
        Only the mean's parameters change; the other layers and any random stream are untouched."""
        head = self.mean_head()
        with th.no_grad():
            head.weight.zero_()
            if head.bias is not None:
                head.bias.zero_()

    if TYPE_CHECKING:

        def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor | None]:
            """Joint actions and per-agent log-probabilities (``None``: deterministic actors)."""


class MultiAgentActor(PerAgentActorMixin, Actor):
    """
    Stochastic per-agent actors ``pi_m(a_m | s)`` (eq. 22) with SB3's squashed Gaussian per agent.

    Takes :class:`~stable_baselines3.sac.policies.Actor`'s parameters, plus:

    :param n_agents: Number of agents ``N``; the joint action is agent-major.
    :param local_obs_indices: ``None`` for actors that see the global state, else the ``(N, L)``
        indices of each agent's local observation (SAL).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: nn.Module,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        use_sde: bool = False,
        log_std_init: float = -3,
        full_std: bool = True,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        normalize_images: bool = True,
        n_agents: int = 1,
        local_obs_indices: list[list[int]] | None = None,
    ):
        if use_sde:
            raise ValueError("gSDE (`use_sde=True`) is not supported by the multi-agent actors.")
        super().__init__(
            observation_space,
            action_space,
            net_arch,
            features_extractor,
            features_dim,
            activation_fn=activation_fn,
            use_sde=False,
            log_std_init=log_std_init,
            full_std=full_std,
            use_expln=use_expln,
            clip_mean=clip_mean,
            normalize_images=normalize_images,
        )
        inputs, input_dim = self._set_agents(action_space, n_agents, features_dim, local_obs_indices)
        last_dim = net_arch[-1] if len(net_arch) > 0 else input_dim
        # Replace SB3's joint layers by per-agent ones (evaluated by get_action_dist_params below).
        latent_layers = create_batched_mlp(n_agents, input_dim, -1, net_arch, activation_fn)
        self.latent_pi = BatchedSequential(inputs, *latent_layers)
        self.mu = nn.Sequential(BatchedLinear(n_agents, last_dim, self.agent_action_dim), MembersToBatch())  # type: ignore[assignment]
        self.log_std = nn.Sequential(BatchedLinear(n_agents, last_dim, self.agent_action_dim), MembersToBatch())  # type: ignore[assignment]
        # One row per (sample, agent): log-probabilities come out per agent.
        self.action_dist = SquashedDiagGaussianDistribution(self.agent_action_dim)  # type: ignore[assignment]

    def mean_head(self) -> BatchedLinear:
        """The mean head of the squashed Gaussian (the log-std head beside it keeps its initialisation)."""
        head = cast(nn.Sequential, self.mu)[0]
        assert isinstance(head, BatchedLinear)
        return head

    def get_action_dist_params(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        """
        SB3's parameters of the action distribution, per agent: means and log standard deviations
        (clamped as SB3 does), each of shape ``(B * N, d)``.

        The mean and log-std heads are evaluated in one product: one pass over the latent instead
        of two, and one input gradient instead of two summed ones.
        """
        features = self.extract_features(obs, self.features_extractor)
        mean_head, log_std_head = self.mean_head(), cast(nn.Sequential, self.log_std)[0]
        assert isinstance(log_std_head, BatchedLinear)
        assert mean_head.bias is not None and log_std_head.bias is not None
        weight = th.cat([mean_head.weight, log_std_head.weight], dim=2)
        bias = th.cat([mean_head.bias, log_std_head.bias], dim=2)
        if is_fusable_relu(self.latent_pi[-1]):  # the last ReLU runs with the heads (see relu_linear)
            heads = relu_linear(run_layers(list(self.latent_pi)[:-1], features), weight, bias)
        else:
            heads = th.baddbmm(bias, self.latent_pi(features), weight)
        heads = MembersToBatch()(heads)  # (B * N, 2 d)
        # float32 under torch.autocast (update_precision="bfloat16"): the squashed Gaussian's log-probability
        # stays in full precision (`.float()` is a no-op otherwise).
        mean_actions, log_std = heads.float().split(self.agent_action_dim, dim=1)
        return mean_actions, th.clamp(log_std, LOG_STD_MIN, LOG_STD_MAX), {}

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        """:return: Joint actions in [-1, 1], shape ``(B, N * d)``."""
        return super().forward(obs, deterministic).reshape(-1, self.n_agents * self.agent_action_dim)

    def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """
        Sample joint actions with the reparametrisation trick.

        :return: Joint actions ``(B, N * d)`` and per-agent log-probabilities ``log pi_m(a_m | s)``,
            shape ``(B, N)``.
        """
        actions, log_prob = Actor.action_log_prob(self, obs)
        return actions.reshape(-1, self.n_agents * self.agent_action_dim), log_prob.reshape(-1, self.n_agents)


class MultiAgentPolicy(SACPolicy):
    """
    Actor-critic policy for the multi-agent algorithms: per-agent actors, per-agent (twin) critics and
    their targets. It takes :class:`~stable_baselines3.sac.policies.SACPolicy`'s parameters, plus:

    :param layout: How the joint state and action split into agents
        (:class:`~sb3_hmcd.common.layout.AgentLayout`, filled in by the algorithm); ``None`` is one agent.
    :param local_observations: Whether the actors see only their local observation (needs the
        layout's observation blocks).
    :param target_actor: Whether to keep target actors (eq. 23 samples the next action from them).
    :param zero_action_init: Whether the actors' mean layer starts at zero, so that every actor's deterministic
        action is 0 until the first gradient step (in the env's residual frame, ``residual_base``, the scripted
        base policy itself, as residual policy learning starts). ``False`` keeps SB3's initialisation.

    This class builds stochastic actors and centralised MLP critics (:attr:`critic_class`); an
    algorithm with other networks subclasses it and overrides :meth:`make_actor` or :meth:`make_critic`
    (or just :attr:`critic_class`). With the default Adam optimizer and no ``optimizer_kwargs``, Adam
    runs fused (``fused=True``).
    """

    actor: PerAgentActorMixin  # type: ignore[assignment]
    critic: MultiAgentCritic  # type: ignore[assignment]
    critic_target: MultiAgentCritic  # type: ignore[assignment]
    actor_target: PerAgentActorMixin | None

    #: Critic built by :meth:`make_critic`.
    critic_class: ClassVar[type[MultiAgentCritic]] = CentralisedCritic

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
    ):
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"The multi-agent policies need a flat Box state space, got {observation_space}.")
        obs_dim, action_dim = int(observation_space.shape[0]), get_action_dim(action_space)
        if layout is None:
            layout = AgentLayout(1, action_dim, obs_dim)
        if (layout.obs_dim, layout.action_dim) != (obs_dim, action_dim):
            raise ValueError(
                f"The layout's state and joint action sizes ({layout.obs_dim}, {layout.action_dim}) differ from "
                f"the spaces' ({obs_dim}, {action_dim})."
            )
        if optimizer_kwargs is None and optimizer_class in (th.optim.Adam, th.optim.AdamW):
            # One fused kernel per (stacked) parameter instead of the per-op default (docs/performance.md).
            optimizer_kwargs = {"fused": True}
        # Needed by ``_build``, which the parent constructor calls.
        self.layout = layout
        self.local_observations = local_observations
        self.target_actor = target_actor
        self.zero_action_init = bool(zero_action_init)
        if local_observations:
            layout.local_obs_indices()  # raises a clear error when the layout has no observation blocks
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
        )

    @property
    def n_agents(self) -> int:
        """Number of agents."""
        return self.layout.n_agents

    def local_obs_indices(self) -> list[list[int]]:
        """``(N, L)`` indices of each agent's local observation in the state (see :class:`AgentLayout`)."""
        return self.layout.local_obs_indices().tolist()

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        if self.zero_action_init:
            self.actor.zero_mean_head()
        self.actor_target = None
        if self.target_actor:
            # Target actors (eq. 26); no optimizer, always in eval mode.
            self.actor_target = self.make_actor(features_extractor=None)
            self.actor_target.load_state_dict(self.actor.state_dict())
            self.actor_target.set_training_mode(False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            layout=self.layout,
            local_observations=self.local_observations,
            target_actor=self.target_actor,
            zero_action_init=self.zero_action_init,
            share_features_extractor=self.share_features_extractor,
        )
        return data

    def set_training_mode(self, mode: bool) -> None:
        """SB3's ``set_training_mode``, skipped when the policy is already in ``mode`` (SB3 calls it twice per
        slot; walking the module trees costs more than the small networks' forward pass in a rollout)."""
        if self.training != mode:
            super().set_training_mode(mode)

    def _actor_local_obs_indices(self) -> list[list[int]] | None:
        return self.local_obs_indices() if self.local_observations else None

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> PerAgentActorMixin:  # type: ignore[override]
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return MultiAgentActor(
            **actor_kwargs, n_agents=self.n_agents, local_obs_indices=self._actor_local_obs_indices()
        ).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentCritic:  # type: ignore[override]
        return self._make_critic(self.critic_class, features_extractor)

    def _make_critic(
        self, critic_class: type[MultiAgentCritic], features_extractor: BaseFeaturesExtractor | None, **kwargs: Any
    ) -> MultiAgentCritic:
        """A ``critic_class`` with SB3's critic arguments, ``n_agents`` and the extra ``kwargs``."""
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return critic_class(**critic_kwargs, n_agents=self.n_agents, **kwargs).to(self.device)
