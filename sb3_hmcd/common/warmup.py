"""Warm-up actions flown by a given policy instead of uniform random ones (``warmup_policy``).

SB3's off-policy algorithms fill the replay buffer with ``learning_starts`` slots of uniformly random
actions before the first gradient step. With ``warmup_policy`` those slots are flown by another policy (a
scripted reference, or a trained model) with Gaussian noise of ``warmup_noise_std`` on its normalised
actions, so that the buffer starts with transitions from where that policy goes. After the warm-up the
learner acts on its own; the warm-up transitions stay in the buffer like any others.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces

__all__ = ["PredictsActions", "check_warmup", "warmup_actions"]


class PredictsActions(Protocol):
    """Anything with SB3's ``predict``: a model, :class:`~sb3_hmcd.RandomAgent`, a scripted policy."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[np.ndarray, Any]: ...


def check_warmup(warmup_policy: Any, warmup_noise_std: float) -> None:
    """Raise ``ValueError`` naming the keyword for a policy without ``predict`` or a bad noise level."""
    if warmup_policy is not None and not callable(getattr(warmup_policy, "predict", None)):
        raise ValueError(
            f"`warmup_policy` must have SB3's predict(observation, deterministic=...) method, got {warmup_policy!r}."
        )
    if not (np.isfinite(warmup_noise_std) and warmup_noise_std >= 0.0):
        raise ValueError(f"`warmup_noise_std` must be a finite number >= 0, got {warmup_noise_std}.")


def warmup_actions(
    warmup_policy: PredictsActions,
    observations: np.ndarray,
    action_space: spaces.Box,
    scale_action: Callable[[np.ndarray], np.ndarray],
    noise_std: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """The warm-up policy's actions with noise, normalised to ``[-1, 1]`` (SB3's ``buffer_action``).

    :param warmup_policy: the policy that flies the warm-up.
    :param observations: the envs' current observations, shape ``(n_envs, obs_dim)``.
    :param action_space: the env's action space (the policy's actions are in its units).
    :param scale_action: maps env actions to ``[-1, 1]`` (the SB3 policy's ``scale_action``).
    :param noise_std: standard deviation of the Gaussian noise added to each normalised action component.
    :param rng: the generator of the noise (the action space's, which checkpoints save).
    :return: normalised actions, shape ``(n_envs, action_dim)``, clipped to ``[-1, 1]``.
    :raises ValueError: when the policy's actions do not have the action space's shape.
    """
    actions, _ = warmup_policy.predict(observations, deterministic=True)
    actions = np.asarray(actions, dtype=np.float64).reshape(observations.shape[0], -1)
    if actions.shape[1:] != action_space.shape:
        raise ValueError(
            f"`warmup_policy` returned actions of shape {actions.shape[1:]}; "
            f"the env's action space has shape {action_space.shape}."
        )
    scaled = scale_action(actions)
    if noise_std > 0.0:
        scaled = scaled + rng.normal(0.0, noise_std, size=scaled.shape)
    return np.clip(scaled, -1.0, 1.0).astype(np.float32)
