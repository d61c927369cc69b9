"""MASAC baseline (paper Sec. V-C-1 and VI-A)."""

from __future__ import annotations

from typing import TypeVar

from stable_baselines3.common.type_aliases import MaybeCallback

from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC

__all__ = ["MASAC"]

SelfMASAC = TypeVar("SelfMASAC", bound="MASAC")


class MASAC(MultiAgentSAC):
    """
    Multi-agent SAC with centralised MLP critics ``Q_m(s, a)`` (CTDE): HMCD without the attention
    critic and without the velocity transition (eqs. 22-26).

    Takes every parameter of :class:`MultiAgentSAC`, with the paper's defaults.

    It is :class:`MultiAgentSAC` with ``critic_type="mlp"``, target actors and
    ``velocity_transition=False`` (its defaults); the class only names the baseline.
    """

    critic_type = "mlp"

    def learn(
        self: SelfMASAC,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "MASAC",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMASAC:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
