"""The base of the scripted reference policies: observation decoding and SB3's ``predict`` interface.

A scripted policy is a rule from what the centralised env's observation holds (UAV and user positions, m)
to physical per-UAV actions ``(I_m, v_m, phi_m, omega_m)``; :meth:`ScriptedPolicy.predict` turns them into
the normalised joint action of ``StarRisUvaa-v0`` (in the scenario's ``horizontal_action`` frame), so every
evaluation loop that runs a trained model runs a scripted policy unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .actions import physical_to_normalised
from .config import ScenarioConfig
from .core import observation_scaling
from .scenario import Scenario

__all__ = ["ScriptedPolicy"]


class ScriptedPolicy:
    """Base class: a fixed rule from the observed positions (m) to physical actions, behind ``predict``.

    Subclasses override :meth:`physical_actions` (a rule of the UAV positions alone) or
    :meth:`observation_actions` (a rule that also reads the users' positions, or keeps a memory of earlier
    observations of the same env; ``row`` tells the envs of a batch apart).

    :param config: the scenario the policy acts in (the env's ``config`` attribute).
    :raises ValueError: for a config with a residual frame (``residual_base``), whose actions it cannot write.
    """

    #: Name used in comparison tables and by :func:`~star_ris_uvaa.scripted.make_scripted_policy`.
    name = "scripted"

    def __init__(self, config: ScenarioConfig) -> None:
        if config.residual_base != "none":
            raise ValueError(
                f"a scripted policy acts in the absolute action frame, but residual_base={config.residual_base!r}; "
                "build it for config.replace(residual_base='none') and run it on an env without the residual frame"
            )
        self.config = config
        self.scenario = Scenario(config)
        self.n_uavs = config.n_uavs
        self._obs_mid, self._obs_half = observation_scaling(self.scenario)

    def _raw(self, observation: np.ndarray) -> np.ndarray:
        return self._obs_mid + np.asarray(observation, dtype=float) * self._obs_half

    def _state(self, observation: np.ndarray) -> np.ndarray:
        """Eq. 18's normalised state ``(..., 3 N + 4)`` of an observation (without the phase features of
        ``observe_phases``)."""
        observation = np.asarray(observation, dtype=float)
        if not self.config.observe_phases:
            return observation
        n = self.n_uavs
        blocks = observation[..., : 7 * n].reshape(*observation.shape[:-1], n, 7)[..., :3]
        return np.concatenate([blocks.reshape(*observation.shape[:-1], 3 * n), observation[..., 7 * n :]], axis=-1)

    def uav_positions(self, observation: np.ndarray) -> np.ndarray:
        """UAV positions ``(..., N, 3)`` (m) from observations ``(..., 3 N + 4)`` (``(..., 7 N + 4)`` with
        ``observe_phases``)."""
        raw = self._raw(self._state(observation))[..., : 3 * self.n_uavs]
        return raw.reshape(*raw.shape[:-1], self.n_uavs, 3)

    def user_positions(self, observation: np.ndarray) -> np.ndarray:
        """Ground positions ``(x, y)`` of the K and J users, shape ``(..., 2, 2)`` (m), from observations
        ``(..., 3 N + 4)`` (``(..., 7 N + 4)`` with ``observe_phases``)."""
        raw = self._raw(self._state(observation))[..., 3 * self.n_uavs :]
        return raw.reshape(*raw.shape[:-1], 2, 2)

    def physical_actions(self, positions: np.ndarray) -> np.ndarray:
        """Per-UAV physical actions ``(I_m, v_m, phi_m, omega_m)``, shape ``(N, 4)``, for positions ``(N, 3)`` (m)."""
        raise NotImplementedError

    def observation_actions(self, observation: np.ndarray, row: int, episode_start: bool) -> np.ndarray:
        """Physical actions ``(N, 4)`` for one env's normalised observation ``(3 N + 4,)``.

        :param observation: the observation of env ``row`` of the batch.
        :param row: index of the env in the batch (0 for a single observation).
        :param episode_start: whether the caller says that this observation starts an episode.
        """
        return self.physical_actions(self.uav_positions(observation))

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Joint normalised actions in ``[-1, 1]`` (shape ``(4 N,)``, or ``(n_envs, 4 N)`` for a batch).

        :param observation: the centralised env's observation, shape ``(3 N + 4,)`` or ``(n_envs, 3 N + 4)``.
        :param state: unused (no recurrent state); kept for the Stable-Baselines3 signature.
        :param episode_start: per env, whether its observation starts an episode (None: not known).
        :param deterministic: unused (the policy is deterministic).
        :return: ``(action, None)``.
        """
        observation = np.asarray(observation, dtype=float)
        batch = observation.reshape(-1, observation.shape[-1])
        starts = np.zeros(len(batch), dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool)
        starts = np.broadcast_to(starts.reshape(-1), (len(batch),))
        actions = np.stack([self.observation_actions(row, i, bool(starts[i])) for i, row in enumerate(batch)])
        joint = physical_to_normalised(actions, self.config).reshape(batch.shape[0], -1).astype(np.float32)
        return (joint[0] if observation.ndim == 1 else joint), None
