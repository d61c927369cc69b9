"""HMCD: heterogeneous multi-agent collaborative dynamic optimisation (paper Sec. V-C, Algorithm 2)."""

from __future__ import annotations

from typing import Any, ClassVar

from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv

from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.hmcd.policies import HMCDPolicy

__all__ = ["HMCD"]


class HMCD(MultiAgentSAC):
    """
    HMCD's UAV learner: multi-agent SAC with collaboration-aware self-attention critics (eqs. 27-28)
    and the adaptive velocity transition (eq. 29).

    Each UAV ``m`` has an actor ``pi_m(a_m | s)`` (eq. 22) and twin critics
    ``Q_m(s, a) = f_m(g_m(s, a_m), x_m)`` that attend to the other UAVs' actions; targets, losses and
    soft updates follow eqs. 23-26 with each UAV's own reward (see :class:`MultiAgentSAC`). During
    training rollouts, the speed a UAV flies is blended with a guidance speed around the
    maximum-endurance speed ``v_me``, from pure guidance at the start to pure policy at the end, and the
    blended action is what the replay buffer stores (warm-up actions are blended too; ``predict`` and
    evaluation use the policy's own actions). The STAR-RIS agent (ATSO, Algorithm 1) acts inside
    the environment step, so every algorithm and evaluation shares it.

    Takes every parameter of :class:`MultiAgentSAC` (with the paper's defaults: lr 7e-4, gamma 0.90,
    tau 0.005, batch 256, alpha 0.01), plus:

    :param policy: The policy model (``"MlpPolicy"``: :class:`~sb3_hmcd.hmcd.policies.HMCDPolicy`).
    :param env: The environment.
    :param attention: Use the attention critic (eqs. 27-28); ``False`` is the ablation with
        centralised MLP critics (the policy's ``attention`` keyword).
    :param velocity_transition: Use the adaptive velocity transition (eq. 29); ``False`` is the
        ablation without it.
    :param kwargs: Further :class:`MultiAgentSAC` parameters.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": HMCDPolicy}  # type: ignore[assignment]
    policy: HMCDPolicy  # type: ignore[assignment]

    def __init__(
        self,
        policy: str | type[HMCDPolicy],
        env: GymEnv | str,
        attention: bool = True,
        velocity_transition: bool = True,
        **kwargs: Any,
    ):
        self.attention = attention
        super().__init__(policy, env, velocity_transition=velocity_transition, **kwargs)

    def _policy_structure(self) -> dict[str, Any]:
        return {**super()._policy_structure(), "attention": self.attention}
