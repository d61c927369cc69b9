"""HMCD: heterogeneous multi-agent collaborative dynamic optimisation (paper Sec. V-C, Algorithm 2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import LinearSchedule

from sb3_hmcd.common.hyperparameters import MultiAgentSACHyperparameters
from sb3_hmcd.common.layout import get_env_attr
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.hmcd.policies import HMCDPolicy
from sb3_hmcd.hmcd.velocity import VelocityGuidance, blend_velocity

__all__ = ["HMCD", "HMCDHyperparameters"]


@dataclass(frozen=True)
class HMCDHyperparameters(MultiAgentSACHyperparameters):
    """
    :class:`~sb3_hmcd.common.hyperparameters.MultiAgentSACHyperparameters` plus HMCD's own keywords.

    :param velocity_transition: Whether eq. 29 runs in the training rollouts.
    :param velocity_transition_fraction: Fraction of the training after which ``zeta`` reaches 1, in (0, 1].
    """

    velocity_transition: bool
    velocity_transition_fraction: float

    def check(self) -> None:
        super().check()
        if not 0.0 < self.velocity_transition_fraction <= 1.0:
            fraction = self.velocity_transition_fraction
            raise ValueError(f"`velocity_transition_fraction` must lie in (0, 1], got {fraction}.")


class HMCD(MultiAgentSAC):
    """
    HMCD's UAV learner: multi-agent SAC with collaboration-aware self-attention critics (eqs. 27-28)
    and the adaptive velocity transition (eq. 29).

    Each UAV ``m`` has an actor ``pi_m(a_m | s)`` (eq. 22) and twin critics
    ``Q_m(s, a) = f_m(g_m(s, a_m), x_m)`` that attend to the other UAVs' actions; targets, losses and
    soft updates follow eqs. 23-26 with each UAV's own reward (see :class:`MultiAgentSAC`). During
    training rollouts, the speed a UAV flies is blended with a guidance speed around the
    maximum-endurance speed ``v_me``, from pure guidance at the start to pure policy at the end, and the
    blended action is what the replay buffer stores (SB3's random warm-up actions are blended too; a
    ``warmup_policy`` flies its own speeds, and ``predict`` and evaluation use the policy's own actions).
    The STAR-RIS agent (ATSO, Algorithm 1) acts inside the environment step, so every algorithm and
    evaluation shares it.

    Takes every parameter of :class:`MultiAgentSAC` (with the paper's defaults: lr 7e-4, gamma 0.90,
    tau 0.005, batch 256, alpha 0.01), plus:

    :param policy: The policy model (``"MlpPolicy"``: :class:`~sb3_hmcd.hmcd.policies.HMCDPolicy`).
    :param env: The environment.
    :param attention: Use the attention critic (eqs. 27-28); ``False`` is the ablation with
        centralised MLP critics (the policy's ``attention`` keyword).
    :param velocity_transition: Use the adaptive velocity transition (eq. 29); ``False`` is the
        ablation without it.
    :param velocity_guidance: ``{"action_index", "v_min", "v_max", "v_me", "sigma"}`` (and optionally
        ``"frame"``) for eq. 29 (:class:`~sb3_hmcd.hmcd.velocity.VelocityGuidance`); ``None`` reads the env's
        ``velocity_guidance`` attribute.
    :param velocity_transition_fraction: Fraction of the training after which ``zeta`` reaches 1
        (``zeta`` grows linearly with the progress ``n / N_E``; the paper uses the whole run, 1.0).
    :param kwargs: Further :class:`MultiAgentSAC` parameters.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": HMCDPolicy}  # type: ignore[assignment]
    policy: HMCDPolicy  # type: ignore[assignment]
    hyperparameter_class: ClassVar[type[MultiAgentSACHyperparameters]] = HMCDHyperparameters

    def __init__(
        self,
        policy: str | type[HMCDPolicy],
        env: GymEnv | str,
        attention: bool = True,
        velocity_transition: bool = True,
        velocity_guidance: dict[str, Any] | None = None,
        velocity_transition_fraction: float = 1.0,
        **kwargs: Any,
    ):
        self.attention = attention
        self.velocity_transition = velocity_transition
        self.velocity_guidance = velocity_guidance
        self.velocity_transition_fraction = velocity_transition_fraction
        super().__init__(policy, env, **kwargs)

    def _policy_structure(self) -> dict[str, Any]:
        return {**super()._policy_structure(), "attention": self.attention}

    def _setup_layout(self) -> None:
        super()._setup_layout()
        guidance = (
            self.velocity_guidance
            if self.velocity_guidance is not None
            else get_env_attr(self.env, "velocity_guidance")
        )
        self._velocity_guidance: VelocityGuidance | None = None
        if guidance is not None:
            self._velocity_guidance = VelocityGuidance.from_dict(guidance, self.layout.agent_action_dim)
            self.velocity_guidance = self._velocity_guidance.to_dict()
        elif self.velocity_transition:
            raise ValueError(
                "`velocity_transition=True` needs `velocity_guidance` = {'action_index', 'v_min', 'v_max', 'v_me', "
                "'sigma'}: pass it as a keyword or expose it as the environment's `velocity_guidance` attribute."
            )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_velocity_guidance"]

    def velocity_zeta(self) -> float:
        """Interpolation factor ``zeta`` of eq. 29: the training progress, in [0, 1]."""
        schedule = LinearSchedule(0.0, 1.0, self.velocity_transition_fraction)
        return float(np.clip(schedule(self._current_progress_remaining), 0.0, 1.0))

    def _agent_speeds(self, scaled_actions: np.ndarray) -> np.ndarray:
        """Horizontal speeds (m/s) of normalised joint actions ``(n_envs, N * action_dim)``, shape ``(n_envs, N)``."""
        assert self._velocity_guidance is not None
        blocks = scaled_actions.reshape(scaled_actions.shape[0], self.layout.n_agents, self.layout.agent_action_dim)
        return self._velocity_guidance.speeds(blocks)

    def _rollout_action(self, buffer_action: np.ndarray, from_warmup_policy: bool) -> np.ndarray:
        """
        Eq. 29 on the rollout's action (not on a ``warmup_policy``'s: it guides the learner's policy, not
        another one), logging ``rollout/zeta`` and the policy's and the flown speeds (only the flown speed
        without the velocity transition).
        """
        guidance = self._velocity_guidance
        if self.velocity_transition and not from_warmup_policy:
            assert guidance is not None
            zeta = self.velocity_zeta()
            policy_speed = self._agent_speeds(buffer_action)
            buffer_action, flown_speed = blend_velocity(
                buffer_action, zeta, guidance, self.layout.n_agents, self.layout.agent_action_dim
            )
            self.logger.record_mean("rollout/zeta", zeta)
            self.logger.record_mean("rollout/policy_speed_mps", float(policy_speed.mean()))
            self.logger.record_mean("rollout/flown_speed_mps", float(flown_speed.mean()))
        elif guidance is not None:
            self.logger.record_mean("rollout/flown_speed_mps", float(self._agent_speeds(buffer_action).mean()))
        return buffer_action
