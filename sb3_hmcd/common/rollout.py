"""The actions a multi-agent learner flies in its training rollouts (paper Algorithm 2, lines 5-6).

:class:`GuidedRolloutSAC` is SB3's ``SAC`` with its ``_sample_action`` extended: during the
``learning_starts`` warm-up a ``warmup_policy`` may fly instead of uniformly random actions
(:mod:`sb3_hmcd.common.warmup`); afterwards the policy's action is blended with the energy-optimal speed by
the adaptive velocity transition (eq. 29, :mod:`sb3_hmcd.common.velocity`). The blended action is what the
UAVs fly and what the replay buffer stores. It also logs the rollout's speeds, ``zeta`` and saturation.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.utils import LinearSchedule

from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.velocity import VelocityGuidance, blend_velocity
from sb3_hmcd.common.warmup import warmup_actions

__all__ = ["SATURATED", "GuidedRolloutSAC"]

#: An action component with ``|a| > SATURATED`` (normalised) counts as saturated in the logs: the tanh
#: squashing sits on its flat tail there, so the gradient through it is small.
SATURATED = 0.99


class GuidedRolloutSAC(SAC):
    """SAC whose rollout actions come from a warm-up policy or pass through eq. 29 (set up by a subclass).

    The subclass (:class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`) sets the attributes below.
    """

    layout: AgentLayout
    warmup_policy: Any
    warmup_noise_std: float
    velocity_transition: bool
    velocity_transition_fraction: float
    _velocity_guidance: VelocityGuidance | None

    def velocity_zeta(self) -> float:
        """Interpolation factor ``zeta`` of eq. 29: the training progress, in [0, 1]."""
        schedule = LinearSchedule(0.0, 1.0, self.velocity_transition_fraction)
        return float(np.clip(schedule(self._current_progress_remaining), 0.0, 1.0))

    def _agent_speeds(self, scaled_actions: np.ndarray) -> np.ndarray:
        """Horizontal speeds (m/s) of normalised joint actions ``(n_envs, N * action_dim)``, shape ``(n_envs, N)``."""
        assert self._velocity_guidance is not None
        blocks = scaled_actions.reshape(scaled_actions.shape[0], self.layout.n_agents, self.layout.agent_action_dim)
        return self._velocity_guidance.speeds(blocks)

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        # A warm-up policy flies its own speeds: eq. 29 guides the learner's policy, not another one.
        flies_warmup = self.warmup_policy is not None and self.num_timesteps < learning_starts
        if flies_warmup:
            space = self.action_space
            assert isinstance(space, spaces.Box) and isinstance(self._last_obs, np.ndarray)
            buffer_action = warmup_actions(
                self.warmup_policy,
                self._last_obs,
                space,
                self.policy.scale_action,
                self.warmup_noise_std,
                space.np_random,
            )
            action = self.policy.unscale_action(buffer_action)
        else:
            action, buffer_action = super()._sample_action(learning_starts, action_noise, n_envs)
        guidance = self._velocity_guidance
        if self.velocity_transition and not flies_warmup:
            assert guidance is not None
            zeta = self.velocity_zeta()
            policy_speed = self._agent_speeds(buffer_action)
            buffer_action, flown_speed = blend_velocity(
                buffer_action, zeta, guidance, self.layout.n_agents, self.layout.agent_action_dim
            )
            action = self.policy.unscale_action(buffer_action)
            self.logger.record_mean("rollout/zeta", zeta)
            self.logger.record_mean("rollout/policy_speed_mps", float(policy_speed.mean()))
            self.logger.record_mean("rollout/flown_speed_mps", float(flown_speed.mean()))
        elif guidance is not None:
            self.logger.record_mean("rollout/flown_speed_mps", float(self._agent_speeds(buffer_action).mean()))
        self.logger.record_mean("rollout/saturated_fraction", float(np.mean(np.abs(buffer_action) > SATURATED)))
        if not np.all(np.isfinite(buffer_action)):
            raise ValueError(
                f"The policy produced non-finite actions {buffer_action}; they were not stored. "
                "Check the observations and the learning rate."
            )
        return action, buffer_action
