"""The actions a multi-agent learner flies in its training rollouts (paper Algorithm 2, lines 5-6).

:class:`GuidedRolloutSAC` is SB3's ``SAC`` with its ``_sample_action`` extended: during the
``learning_starts`` warm-up a ``warmup_policy`` may fly instead of uniformly random actions
(:mod:`sb3_hmcd.common.warmup`); then every rollout action passes through :meth:`~GuidedRolloutSAC._rollout_action`,
the extension point an algorithm overrides to change what the agents fly (HMCD's adaptive velocity
transition, eq. 29, :class:`~sb3_hmcd.hmcd.HMCD`). The returned action is what the agents fly and what the
replay buffer stores. It also logs the rollout's saturation and refuses non-finite actions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.noise import ActionNoise

from sb3_hmcd.common.warmup import warmup_actions

__all__ = ["SATURATED", "GuidedRolloutSAC"]

#: An action component with ``|a| > SATURATED`` (normalised) counts as saturated in the logs: the tanh
#: squashing sits on its flat tail there, so the gradient through it is small.
SATURATED = 0.99


class GuidedRolloutSAC(SAC):
    """SAC whose rollout actions come from a warm-up policy and pass through :meth:`_rollout_action`.

    The subclass (:class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`) sets the attributes below.
    """

    warmup_policy: Any
    warmup_noise_std: float

    def _rollout_action(self, buffer_action: np.ndarray, from_warmup_policy: bool) -> np.ndarray:
        """
        Extension point: the normalised joint action the agents fly (and the buffer stores) in place of
        ``buffer_action``. The identity here; HMCD blends the speeds (eq. 29).

        :param buffer_action: The rollout's normalised joint actions, shape ``(n_envs, N * agent_action_dim)``
            (the policy's, SB3's random warm-up's, or the ``warmup_policy``'s).
        :param from_warmup_policy: Whether they are the ``warmup_policy``'s.
        :return: ``buffer_action`` itself when nothing changes, else a new array of the same shape.
        """
        return buffer_action

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: ActionNoise | None = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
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
        rollout_action = self._rollout_action(buffer_action, flies_warmup)
        if rollout_action is not buffer_action:
            buffer_action, action = rollout_action, self.policy.unscale_action(rollout_action)
        self.logger.record_mean("rollout/saturated_fraction", float(np.mean(np.abs(buffer_action) > SATURATED)))
        if not np.all(np.isfinite(buffer_action)):
            raise ValueError(
                f"The policy produced non-finite actions {buffer_action}; they were not stored. "
                "Check the observations and the learning rate."
            )
        return action, buffer_action
