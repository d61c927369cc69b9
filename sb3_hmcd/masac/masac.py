"""MASAC baseline (paper Sec. V-C-1 and VI-A)."""

from __future__ import annotations

from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC

__all__ = ["MASAC"]


class MASAC(MultiAgentSAC):
    """
    Multi-agent SAC with centralised MLP critics ``Q_m(s, a)`` (CTDE): HMCD without the attention
    critic and without the velocity transition (eqs. 22-26).

    Takes every parameter of :class:`MultiAgentSAC`, with the paper's defaults.

    It is :class:`MultiAgentSAC` with ``critic_type="mlp"``, target actors and
    ``velocity_transition=False`` (its defaults); the class only names the baseline.
    """

    critic_type = "mlp"
