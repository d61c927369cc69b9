"""The multi-agent learners' hyperparameters as one typed, validated config per algorithm.

Each algorithm names its config class (``hyperparameter_class`` of
:class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC`); its ``_check_hyperparameters``, the one place
that checks them, builds the config from the model's attributes (:meth:`MultiAgentSACHyperparameters.of`)
and calls :meth:`~MultiAgentSACHyperparameters.check`, so a bad value fails at construction (and in the
sweep's preflight) with a ``ValueError`` naming its keyword. An algorithm with keywords of its own
subclasses the config, adds the fields and extends ``check``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, TypeVar

import numpy as np
import torch as th

from sb3_hmcd.common.warmup import check_warmup

__all__ = ["ACTOR_OBSERVATIONS", "REWARD_CREDITS", "UPDATE_PRECISIONS", "MultiAgentSACHyperparameters"]

#: Values of ``actor_observation``.
ACTOR_OBSERVATIONS = ("global", "local")
#: Values of ``reward_credit``.
REWARD_CREDITS = ("own", "team")
#: Values of ``update_precision``: the dtype of a gradient step's matrix products (``torch.autocast``).
UPDATE_PRECISIONS: dict[str, th.dtype] = {"float32": th.float32, "bfloat16": th.bfloat16}

SelfHyperparameters = TypeVar("SelfHyperparameters", bound="MultiAgentSACHyperparameters")


@dataclass(frozen=True)
class MultiAgentSACHyperparameters:
    """
    The range-checked keywords of :class:`~sb3_hmcd.common.multi_agent_sac.MultiAgentSAC` (see its
    parameters for their meaning).

    :param ent_coef: A float >= 0, ``"auto"`` or ``"auto_<init > 0>"``.
    :param tau: Soft update coefficient, in [0, 1].
    :param gamma: Discount factor, in [0, 1].
    :param batch_size: Minibatch size, >= 1.
    :param target_update_interval: Gradient steps between soft updates, >= 1.
    :param actor_observation: One of :data:`ACTOR_OBSERVATIONS`.
    :param reward_credit: One of :data:`REWARD_CREDITS`.
    :param reward_scale: A finite number > 0.
    :param clip_target_q: ``True`` or ``False``; ``True`` needs ``gamma < 1``.
    :param compile_networks: ``True`` or ``False``.
    :param update_precision: One of :data:`UPDATE_PRECISIONS`.
    :param warmup_policy: ``None`` or an object with ``predict``.
    :param warmup_noise_std: A finite number >= 0.
    :param actor_learning_starts: An integer >= 0.
    """

    ent_coef: str | float
    tau: float
    gamma: float
    batch_size: int
    target_update_interval: int
    actor_observation: str
    reward_credit: str
    reward_scale: float
    clip_target_q: bool
    compile_networks: bool
    update_precision: str
    warmup_policy: Any
    warmup_noise_std: float
    actor_learning_starts: int

    @classmethod
    def of(cls: type[SelfHyperparameters], model: Any) -> SelfHyperparameters:
        """The config of ``model``, read from its attributes of the same names."""
        return cls(**{field.name: getattr(model, field.name) for field in fields(cls)})

    def check(self) -> None:
        """Raise a ``ValueError`` naming the first hyperparameter that is out of its range."""
        if isinstance(self.ent_coef, str):
            init = self.ent_coef[len("auto_") :] if self.ent_coef.startswith("auto_") else None
            if not (self.ent_coef == "auto" or (init is not None and _is_positive_float(init))):
                raise ValueError(
                    f"`ent_coef` must be a float >= 0, 'auto' or 'auto_<init > 0>', got {self.ent_coef!r}."
                )
        elif not float(self.ent_coef) >= 0.0:
            raise ValueError(f"`ent_coef` must be >= 0, got {self.ent_coef}.")
        if not 0.0 <= self.tau <= 1.0:
            raise ValueError(f"`tau` must lie in [0, 1], got {self.tau}.")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"`gamma` must lie in [0, 1], got {self.gamma}.")
        if self.batch_size < 1:
            raise ValueError(f"`batch_size` must be >= 1, got {self.batch_size}.")
        if self.target_update_interval < 1:
            raise ValueError(f"`target_update_interval` must be >= 1, got {self.target_update_interval}.")
        if self.actor_observation not in ACTOR_OBSERVATIONS:
            raise ValueError(
                f"`actor_observation` must be one of {list(ACTOR_OBSERVATIONS)}, got {self.actor_observation!r}."
            )
        if self.reward_credit not in REWARD_CREDITS:
            raise ValueError(f"`reward_credit` must be one of {list(REWARD_CREDITS)}, got {self.reward_credit!r}.")
        if not (np.isfinite(self.reward_scale) and self.reward_scale > 0.0):
            raise ValueError(f"`reward_scale` must be a finite number > 0, got {self.reward_scale}.")
        if not isinstance(self.clip_target_q, bool):
            raise ValueError(f"`clip_target_q` must be True or False, got {self.clip_target_q!r}.")
        if self.clip_target_q and not self.gamma < 1.0:
            raise ValueError(f"`clip_target_q` needs `gamma` < 1 (no return range exists), got {self.gamma}.")
        if not isinstance(self.compile_networks, bool):
            raise ValueError(f"`compile_networks` must be True or False, got {self.compile_networks!r}.")
        if not (isinstance(self.update_precision, str) and self.update_precision in UPDATE_PRECISIONS):
            raise ValueError(
                f"`update_precision` must be one of {list(UPDATE_PRECISIONS)}, got {self.update_precision!r}."
            )
        check_warmup(self.warmup_policy, self.warmup_noise_std)
        starts = self.actor_learning_starts
        if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 0:
            raise ValueError(f"`actor_learning_starts` must be an integer >= 0, got {starts!r}.")


def _is_positive_float(text: str) -> bool:
    try:
        return float(text) > 0.0
    except ValueError:
        return False
