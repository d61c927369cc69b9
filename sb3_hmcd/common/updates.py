"""The per-agent losses of one gradient step of the multi-agent SAC core (paper eqs. 23-25).

:class:`PerAgentUpdates` holds the pieces that
:meth:`MultiAgentSAC.train <sb3_hmcd.common.multi_agent_sac.MultiAgentSAC.train>` runs for every gradient
step: the per-agent temperature loss, the soft targets of eq. 23, the critic loss of eq. 24 and the actor
loss of eq. 25, each for all agents at once, and the per-agent logging of their statistics.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th

from sb3_hmcd.common.critics import MultiAgentCritic
from sb3_hmcd.common.divergence import clamp_to_return_range, widen_return_range
from sb3_hmcd.common.hyperparameters import UPDATE_PRECISIONS
from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.policies import PerAgentActorMixin
from sb3_hmcd.common.rollout import SATURATED, GuidedRolloutSAC

__all__ = ["PerAgentUpdates"]


class PerAgentUpdates(GuidedRolloutSAC):
    """The losses of eqs. 23-25 over SAC; the subclass (:class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`)
    sets the attributes below and runs them in its ``train``."""

    actor: PerAgentActorMixin  # type: ignore[assignment]
    actor_target: PerAgentActorMixin | None
    critic: MultiAgentCritic  # type: ignore[assignment]
    critic_target: MultiAgentCritic  # type: ignore[assignment]
    layout: AgentLayout
    reward_credit: str
    reward_scale: float
    clip_target_q: bool
    return_range: th.Tensor
    update_precision: str
    _critic_parameters: list[th.Tensor]

    def _forward_precision(self) -> th.autocast:
        """The context of the step's forward passes: ``torch.autocast`` to ``update_precision``'s dtype, off
        for ``"float32"`` (the backward passes run outside it, in the dtypes their forward passes chose)."""
        dtype = UPDATE_PRECISIONS[self.update_precision]
        return th.autocast(self.device.type, dtype=dtype, enabled=dtype != th.float32)

    def _agent_rewards(self, replay_data: Any) -> th.Tensor:
        agent_rewards = getattr(replay_data, "agent_rewards", None)
        if agent_rewards is None or self.reward_credit == "team":  # plain ReplayBuffer: the team reward
            return replay_data.rewards.expand(-1, self.layout.n_agents)
        return agent_rewards

    def _entropy_coefficients(self, log_prob: th.Tensor | None, stats: dict[str, list[th.Tensor]]) -> th.Tensor:
        """One step of the per-agent temperature loss; returns ``alpha_m``, shape ``(N,)``."""
        if log_prob is None or self.ent_coef_optimizer is None or self.log_ent_coef is None:
            return self.ent_coef_tensor
        ent_coef = th.exp(self.log_ent_coef.detach())
        assert isinstance(self.target_entropy, float)
        ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean(dim=0)
        self.ent_coef_optimizer.zero_grad()
        ent_coef_loss.sum().backward()
        self.ent_coef_optimizer.step()
        stats["ent_coef_loss"].append(ent_coef_loss.detach())
        return ent_coef

    def _soft_targets(self, replay_data: Any, ent_coef: th.Tensor, stats: dict[str, list[th.Tensor]]) -> th.Tensor:
        """Eq. 23, each agent with its own reward: the soft targets ``y_m``, shape ``(B, N)``."""
        rewards = self.reward_scale * self._agent_rewards(replay_data)  # (B, N)
        discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
        next_actor = self.actor_target if self.actor_target is not None else self.actor
        with th.no_grad():
            with self._forward_precision():
                next_actions, next_log_prob = next_actor.action_log_prob(replay_data.next_observations)
                next_q = th.stack(self.critic_target(replay_data.next_observations, next_actions)).amin(dim=0)
            bonus = None if next_log_prob is None else ent_coef * next_log_prob
            # One range serves both the divergence check and clip_target_q's clamp.
            widen_return_range(self.return_range, rewards, bonus)
            if bonus is not None:
                next_q = next_q - bonus
            target_q = rewards + (1 - replay_data.dones) * discounts * next_q
            if self.clip_target_q:
                unclipped, target_q = target_q, clamp_to_return_range(target_q, self.return_range, self.gamma)
                stats["target_clipped_fraction"].append((target_q != unclipped).float().mean(dim=0))
        return target_q

    def _critic_step(
        self,
        replay_data: Any,
        target_q: th.Tensor,
        actions_pi: th.Tensor,
        log_prob: th.Tensor | None,
        stats: dict[str, list[th.Tensor]],
    ) -> None:
        """One optimizer step of the critic loss (eq. 24), recording the step's Q and policy statistics."""
        with self._forward_precision():
            current_q = self.critic(replay_data.observations, replay_data.actions)
        stats["q_value"].append(current_q[0].detach().mean(dim=0))
        stats["target_q"].append(target_q.mean(dim=0))
        if log_prob is not None:
            stats["log_prob"].append(log_prob.detach().mean(dim=0))
        own = actions_pi.detach().reshape(-1, self.layout.n_agents, self.layout.agent_action_dim)
        stats["actor_saturated_fraction"].append((own.abs() > SATURATED).float().mean(dim=(0, 2)))
        for name, value in self.critic.log_values().items():
            stats[name].append(value)
        critic_loss = 0.5 * sum(((q - target_q) ** 2).mean(dim=0) for q in current_q)  # eq. 24, (N,)
        assert isinstance(critic_loss, th.Tensor)
        stats["critic_loss"].append(critic_loss.detach())
        self.critic.optimizer.zero_grad()
        critic_loss.sum().backward()
        self.critic.optimizer.step()

    def _actor_step(
        self,
        replay_data: Any,
        actions_pi: th.Tensor,
        log_prob: th.Tensor | None,
        ent_coef: th.Tensor,
        stats: dict[str, list[th.Tensor]],
    ) -> None:
        """
        One optimizer step of the actor loss (eq. 25): agent m's fresh action, the others' from the buffer;
        the critics are frozen so that no gradient is computed for their weights.
        """
        _set_requires_grad(self._critic_parameters, False)
        with self._forward_precision():
            q_pi = self.critic(replay_data.observations, replay_data.actions, own_actions=actions_pi)
        q_pi = th.stack(q_pi).amin(dim=0)
        _set_requires_grad(self._critic_parameters, True)
        actor_loss = -q_pi.mean(dim=0)
        if log_prob is not None:
            actor_loss = actor_loss + (ent_coef * log_prob).mean(dim=0)
        stats["actor_loss"].append(actor_loss.detach())
        self.actor.optimizer.zero_grad()
        actor_loss.sum().backward()
        self.actor.optimizer.step()

    def _record_per_agent(self, name: str, values: list[th.Tensor]) -> np.ndarray:
        """Log the mean over the gradient steps as ``train/<name>`` (and per agent); return it."""
        mean = th.stack([value.float() for value in values]).mean(dim=0).cpu().numpy()  # bfloat16 under autocast
        self.logger.record(f"train/{name}", float(np.mean(mean)))
        if mean.ndim == 1:
            for agent, value in enumerate(mean):
                self.logger.record(f"train/{name}_uav_{agent}", float(value))
        return mean


def _set_requires_grad(parameters: list[th.Tensor], requires_grad: bool) -> None:
    for parameter in parameters:
        parameter.requires_grad_(requires_grad)
