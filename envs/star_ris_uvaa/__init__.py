"""STAR-RIS-assisted UAV virtual antenna array simulator (Gymnasium and PettingZoo).

``import star_ris_uvaa`` registers ``StarRisUvaa-v0`` (the centralised env) with Gymnasium, and
``StarRisUvaaPaper-v0``, the same env with the paper's modelling as written (:mod:`star_ris_uvaa.presets`);
``star_ris_uvaa.parallel_env(**config)`` builds the PettingZoo ``ParallelEnv`` and ``env(**config)`` /
``raw_env(**config)`` its AEC view (agents act in turn, the slot runs after the last one). Every factory
takes the :class:`ScenarioConfig` fields and ``render_mode`` (None, ``"rgb_array"``, ``"human"``); the
PettingZoo ones also ``normalised_actions`` (per-UAV actions in ``[-1, 1]`` instead of physical units, see
:mod:`star_ris_uvaa.parallel_env`).
"""

from __future__ import annotations

from importlib import metadata
from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .centralised import StarRisUvaaEnv
from .config import ScenarioConfig
from .oracle import SlotOracle
from .parallel_env import StarRisUvaaParallelEnv
from .presets import PAPER_ENV_ID, PAPER_SCENARIO, preset_scenario
from .registration import register
from .scripted import BestScriptedPolicy, FormationPolicy, make_scripted_policy
from .scripted_family import FormationParameters

__all__ = [
    "ENV_ID",
    "PAPER_ENV_ID",
    "BestScriptedPolicy",
    "FormationParameters",
    "FormationPolicy",
    "ScenarioConfig",
    "SlotOracle",
    "StarRisUvaaEnv",
    "StarRisUvaaParallelEnv",
    "__version__",
    "env",
    "make_scripted_policy",
    "parallel_env",
    "preset_scenario",
    "raw_env",
]

#: The Gymnasium id of :class:`StarRisUvaaEnv` (its ``metadata["name"]``); versions in docs/config.md.
ENV_ID: str = StarRisUvaaEnv.metadata["name"]


def _version() -> str:
    """The installed distribution's version: ``star-ris-uvaa`` (``envs/``) or ``sb3-hmcd`` (the repository)."""
    for distribution in ("star-ris-uvaa", "sb3-hmcd"):
        try:
            return metadata.version(distribution)
        except metadata.PackageNotFoundError:
            continue
    return "0+unknown"


__version__ = _version()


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


register(ENV_ID)
register(PAPER_ENV_ID, PAPER_SCENARIO)
