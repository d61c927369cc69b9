"""Named presets of the experiments: ``default`` (this project's choices) and ``paper`` (the paper as written).

A preset is a scenario (:data:`star_ris_uvaa.presets.PRESETS`) and, for each learner, the zoo-config section of the
preset's Gymnasium id (``StarRisUvaaPaper-v0`` in ``zoo_configs/<algo>.yml``). The zoo CLI reads that section
itself (``--env StarRisUvaaPaper-v0``); the sweep, the single trial and the main job take ``--preset paper``
and record the scenario and the learner values it sets as ordinary overrides in their result files.
"""

from __future__ import annotations

from typing import Any

import star_ris_uvaa
from experiments.algorithms import UNTRAINED
from experiments.zoo_config import read_zoo_config

#: Preset name -> the Gymnasium id whose zoo-config section holds the learners' values.
PRESET_ENV_IDS: dict[str, str] = {"default": star_ris_uvaa.ENV_ID, "paper": star_ris_uvaa.PAPER_ENV_ID}


def check_preset(preset: str) -> str:
    """``preset`` itself, or a ``ValueError`` naming the known presets."""
    if preset not in PRESET_ENV_IDS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {sorted(PRESET_ENV_IDS)}")
    return preset


def preset_scenario(preset: str) -> dict[str, Any]:
    """The scenario overrides of a preset (:func:`star_ris_uvaa.preset_scenario`)."""
    return star_ris_uvaa.preset_scenario(check_preset(preset))


def preset_hyperparams(preset: str, algo: str) -> dict[str, Any]:
    """The zoo-config values the preset's section of ``algo`` sets differently from its default section
    (empty for the default preset and for untrained policies)."""
    if check_preset(preset) == "default" or algo in UNTRAINED:
        return {}
    default = read_zoo_config(algo)
    section = read_zoo_config(algo, env_id=PRESET_ENV_IDS[preset])
    return {key: value for key, value in section.items() if default.get(key) != value}
