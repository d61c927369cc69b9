"""STAR-RIS-assisted UAV virtual antenna array simulator (Gymnasium and PettingZoo).

``import star_ris_uvaa`` registers ``StarRisUvaa-v0`` (the centralised env) with Gymnasium;
``star_ris_uvaa.parallel_env(**config)`` builds the PettingZoo ``ParallelEnv`` and ``env(**config)`` /
``raw_env(**config)`` its AEC view (agents act in turn, the slot runs after the last one). Every factory
takes the :class:`ScenarioConfig` fields and ``render_mode`` (None, ``"rgb_array"``, ``"human"``); the
PettingZoo ones also ``normalised_actions`` (per-UAV actions in ``[-1, 1]`` instead of physical units, see
:mod:`star_ris_uvaa.parallel_env`).
"""

from __future__ import annotations

from typing import Any

import gymnasium
from pettingzoo import AECEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .centralised import StarRisUvaaEnv
from .config import ScenarioConfig
from .parallel_env import StarRisUvaaParallelEnv

__all__ = ["ENV_ID", "ScenarioConfig", "StarRisUvaaEnv", "StarRisUvaaParallelEnv", "env", "parallel_env", "raw_env"]

ENV_ID = "StarRisUvaa-v0"


def parallel_env(**config: Any) -> StarRisUvaaParallelEnv:
    """The PettingZoo ``ParallelEnv``; keywords are :class:`ScenarioConfig` fields, ``render_mode`` and
    ``normalised_actions``."""
    return StarRisUvaaParallelEnv(**config)


def raw_env(**config: Any) -> AECEnv:
    """The AEC view of :func:`parallel_env` without wrappers (PettingZoo's ``parallel_to_aec`` conversion)."""
    return parallel_to_aec_wrapper(parallel_env(**config))


def env(**config: Any) -> AECEnv:
    """The AEC view of :func:`parallel_env`, wrapped in PettingZoo's ``OrderEnforcingWrapper``."""
    return OrderEnforcingWrapper(raw_env(**config))


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="star_ris_uvaa.centralised:StarRisUvaaEnv")
