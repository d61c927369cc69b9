"""MASAC baseline (paper Sec. V-C-1 and VI-A)."""

from __future__ import annotations

from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC

__all__ = ["MASAC"]


class MASAC(MultiAgentSAC):
    """
    Multi-agent SAC with centralised MLP critics ``Q_m(s, a)`` (CTDE): HMCD without the attention
    critic and without the velocity transition (eqs. 22-26).

    Takes every parameter of :class:`MultiAgentSAC`, with the paper's defaults.

    It is :class:`MultiAgentSAC` with its defaults (the shared
    :class:`~sb3_hmcd.common.policies.MultiAgentPolicy`, target actors, the rollout's own actions); the
    class only names the baseline.
    """
