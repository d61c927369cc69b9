"""STAR-RIS-assisted UAV virtual antenna array simulator (Gymnasium and PettingZoo).

``import star_ris_uvaa`` registers ``StarRisUvaa-v0`` (the centralised env) with Gymnasium;
``star_ris_uvaa.parallel_env(**config)`` builds the PettingZoo ``ParallelEnv``.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from .centralised import StarRisUvaaEnv
from .config import ScenarioConfig
from .parallel_env import StarRisUvaaParallelEnv

__all__ = ["ENV_ID", "ScenarioConfig", "StarRisUvaaEnv", "StarRisUvaaParallelEnv", "parallel_env"]

ENV_ID = "StarRisUvaa-v0"


def parallel_env(**config: Any) -> StarRisUvaaParallelEnv:
    """The PettingZoo ``ParallelEnv``; keywords are :class:`ScenarioConfig` fields."""
    return StarRisUvaaParallelEnv(**config)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="star_ris_uvaa.centralised:StarRisUvaaEnv")
