"""Checks of the multi-agent learners' hyperparameters: a bad value fails at construction, naming its keyword."""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_hmcd.common.warmup import check_warmup

__all__ = ["ACTOR_OBSERVATIONS", "REWARD_CREDITS", "check_hyperparameters"]

#: Values of ``actor_observation``.
ACTOR_OBSERVATIONS = ("global", "local")
#: Values of ``reward_credit``.
REWARD_CREDITS = ("own", "team")


def check_hyperparameters(model: Any) -> None:
    """
    Raise a ``ValueError`` naming the first of a :class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`'s
    hyperparameters that is out of its range.

    :param model: The algorithm, with its constructor keywords set as attributes.
    """
    if isinstance(model.ent_coef, str):
        init = model.ent_coef[len("auto_") :] if model.ent_coef.startswith("auto_") else None
        if not (model.ent_coef == "auto" or (init is not None and _is_positive_float(init))):
            raise ValueError(f"`ent_coef` must be a float >= 0, 'auto' or 'auto_<init > 0>', got {model.ent_coef!r}.")
    elif not float(model.ent_coef) >= 0.0:
        raise ValueError(f"`ent_coef` must be >= 0, got {model.ent_coef}.")
    if not 0.0 <= model.tau <= 1.0:
        raise ValueError(f"`tau` must lie in [0, 1], got {model.tau}.")
    if not 0.0 <= model.gamma <= 1.0:
        raise ValueError(f"`gamma` must lie in [0, 1], got {model.gamma}.")
    if model.batch_size < 1:
        raise ValueError(f"`batch_size` must be >= 1, got {model.batch_size}.")
    if model.target_update_interval < 1:
        raise ValueError(f"`target_update_interval` must be >= 1, got {model.target_update_interval}.")
    if model.actor_observation not in ACTOR_OBSERVATIONS:
        raise ValueError(
            f"`actor_observation` must be one of {list(ACTOR_OBSERVATIONS)}, got {model.actor_observation!r}."
        )
    if model.reward_credit not in REWARD_CREDITS:
        raise ValueError(f"`reward_credit` must be one of {list(REWARD_CREDITS)}, got {model.reward_credit!r}.")
    if not (np.isfinite(model.reward_scale) and model.reward_scale > 0.0):
        raise ValueError(f"`reward_scale` must be a finite number > 0, got {model.reward_scale}.")
    if not isinstance(model.clip_target_q, bool):
        raise ValueError(f"`clip_target_q` must be True or False, got {model.clip_target_q!r}.")
    if model.clip_target_q and not model.gamma < 1.0:
        raise ValueError(f"`clip_target_q` needs `gamma` < 1 (no return range exists), got {model.gamma}.")
    if not isinstance(getattr(model, "compile_networks", False), bool):
        raise ValueError(f"`compile_networks` must be True or False, got {model.compile_networks!r}.")
    check_warmup(model.warmup_policy, model.warmup_noise_std)
    if not 0.0 < model.velocity_transition_fraction <= 1.0:
        fraction = model.velocity_transition_fraction
        raise ValueError(f"`velocity_transition_fraction` must lie in (0, 1], got {fraction}.")


def _is_positive_float(text: str) -> bool:
    try:
        return float(text) > 0.0
    except ValueError:
        return False
