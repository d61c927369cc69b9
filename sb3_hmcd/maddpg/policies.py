"""MADDPG's policy: deterministic per-agent actors ``mu_m(s)`` with centralised MLP critics."""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.td3.policies import Actor as TD3Actor
from torch import nn

from sb3_hmcd.common.policies import MultiAgentPolicy, PerAgentActorMixin
from sb3_hmcd.common.torch_layers import BatchedLinear, BatchedSequential, MembersToBatch, create_batched_mlp

__all__ = ["MADDPGPolicy", "MultiAgentDeterministicActor"]


class MultiAgentDeterministicActor(PerAgentActorMixin, TD3Actor):
    """
    Deterministic per-agent actors ``mu_m(s)`` of MADDPG, batched over agents.

    Takes :class:`~stable_baselines3.td3.policies.Actor`'s parameters, plus ``n_agents`` and
    ``local_obs_indices`` as in :class:`~sb3_hmcd.common.policies.MultiAgentActor`.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: nn.Module,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_agents: int = 1,
        local_obs_indices: list[list[int]] | None = None,
    ):
        super().__init__(
            observation_space,
            action_space,
            net_arch,
            features_extractor,
            features_dim,
            activation_fn=activation_fn,
            normalize_images=normalize_images,
        )
        inputs, input_dim = self._set_agents(action_space, n_agents, features_dim, local_obs_indices)
        layers = create_batched_mlp(
            n_agents, input_dim, self.agent_action_dim, net_arch, activation_fn, squash_output=True
        )
        self.mu = BatchedSequential(inputs, *layers, MembersToBatch())

    def mean_head(self) -> BatchedLinear:
        """The last per-agent layer, before the ``Tanh``."""
        return [module for module in self.mu if isinstance(module, BatchedLinear)][-1]

    def forward(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:  # type: ignore[override]
        """:return: Joint actions in [-1, 1], shape ``(B, N * d)`` (``deterministic`` is ignored)."""
        return super().forward(obs).reshape(-1, self.n_agents * self.agent_action_dim)

    def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, None]:
        """:return: The deterministic joint actions and ``None``: there is no log-probability."""
        return self(obs), None

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        return self(observation)  # type: ignore[arg-type]


class MADDPGPolicy(MultiAgentPolicy):
    """
    MADDPG's actor-critic policy: deterministic per-agent actors ``mu_m(s)`` (and their targets) with
    centralised MLP critics ``Q_m(s, a)``. Takes :class:`~sb3_hmcd.common.policies.MultiAgentPolicy`'s
    parameters; the Gaussian ones (``use_sde``, ``log_std_init``, ``use_expln``, ``clip_mean``) are
    unused.
    """

    actor: MultiAgentDeterministicActor  # type: ignore[assignment]
    actor_target: MultiAgentDeterministicActor | None  # type: ignore[assignment]

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> MultiAgentDeterministicActor:  # type: ignore[override]
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        deterministic_kwargs: dict[str, Any] = {key: actor_kwargs[key] for key in TD3_ACTOR_KEYS}
        return MultiAgentDeterministicActor(
            **deterministic_kwargs, n_agents=self.n_agents, local_obs_indices=self._actor_local_obs_indices()
        ).to(self.device)


#: The keywords of SB3's SAC actor that its TD3 actor takes too.
TD3_ACTOR_KEYS = (
    "observation_space",
    "action_space",
    "net_arch",
    "features_extractor",
    "features_dim",
    "activation_fn",
    "normalize_images",
)
