"""SAL baseline: one independent SAC per UAV on local observations (paper Sec. VI-A)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv

from sb3_hmcd.common.hyperparameters import MultiAgentSACHyperparameters
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.sal.policies import SALPolicy

__all__ = ["SAL", "SALHyperparameters"]


@dataclass(frozen=True)
class SALHyperparameters(MultiAgentSACHyperparameters):
    """:class:`~sb3_hmcd.common.hyperparameters.MultiAgentSACHyperparameters` with local actors only."""

    def check(self) -> None:
        if self.actor_observation != "local":
            given = self.actor_observation
            raise ValueError(f"SAL's actors see local observations only, got actor_observation={given!r}.")
        super().check()


class SAL(MultiAgentSAC):
    """
    Single-agent learning: every UAV runs its own SAC on its local observation ``o_m`` (its own
    position and the users, sliced from the global state by ``observation_layout``), its own action
    and its own reward. Actor ``pi_m(a_m | o_m)``, twin critics ``Q_m(o_m, a_m)``, no centralised
    critic and, as in SAC, no target actor. All UAVs are still computed in one batched network.

    Takes every parameter of :class:`MultiAgentSAC`, with the paper's defaults.

    :param policy: The policy model (``"MlpPolicy"``: :class:`~sb3_hmcd.sal.policies.SALPolicy`).
    :param env: The environment; it (or ``observation_layout``) must describe the state layout.
    :param target_actor: Keep target actors (``False``, as in SAC).
    :param kwargs: Further :class:`MultiAgentSAC` parameters.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": SALPolicy}  # type: ignore[assignment]
    policy: SALPolicy  # type: ignore[assignment]
    default_actor_observation = "local"
    hyperparameter_class: ClassVar[type[MultiAgentSACHyperparameters]] = SALHyperparameters

    def __init__(
        self,
        policy: str | type[SALPolicy],
        env: GymEnv | str,
        target_actor: bool = False,
        **kwargs: Any,
    ):
        super().__init__(policy, env, target_actor=target_actor, **kwargs)
