"""The residual action frame: each UAV's action as a small correction to a scripted policy's.

With ``residual_base`` naming a scripted policy (:data:`~star_ris_uvaa.scripted.SCRIPTED_POLICIES`), every
view reads UAV ``m``'s action block as a residual ``(dI, dx, dy, dz)`` on what that policy does in the slot
(residual policy learning: Silver et al., 2018; Johannink et al., 2019):

- ``I_m = clip(I_base + dI, 0, 1)`` with ``|dI| <= residual_excitation``;
- the UAV's move in the slot is the base's move plus ``(dx, dy, dz)`` (m), each within ``residual_offset_m``:
  the velocity flown is ``v_base + (dx, dy, dz) / slot_s``, its horizontal speed clipped to ``[v_min, v_max]``
  and its climb to ``+-max_vertical_speed_mps``, as every action is.

The normalised action block is the residual divided by ``(residual_excitation, residual_offset_m,
residual_offset_m, residual_offset_m)``, so a zero action flies the base policy exactly, whatever
``horizontal_action`` says (the frame replaces it). The base sees the same observation a learner does and is
asked once per slot, when the observation arrives (:meth:`ResidualFrame.observe`), so that reading the
physical action of a slot twice does not move the base's memory on twice.

Because the base's formation is re-aimed every slot, a residual is an offset from where the base would put
the UAV, not a drift: the next slot's base action flies back to the base's slot. The frame exists for the
finding of docs/learning.md that the coherent line of ``best_scripted`` needs each UAV within about a
centimetre of its place: a residual of a few centimetres keeps a learner's exploration on that ridge.
"""

from __future__ import annotations

import numpy as np

from .actions import residual_bounds
from .config import ScenarioConfig
from .scripted import SCRIPTED_POLICIES, ScriptedPolicy

__all__ = ["ResidualFrame", "residual_bounds"]


class ResidualFrame:
    """The base policy of a residual frame and the physical actions of residuals on it.

    :param config: the scenario; ``config.residual_base`` must name a scripted policy.
    :raises ValueError: when ``config.residual_base`` is ``"none"``.
    """

    def __init__(self, config: ScenarioConfig) -> None:
        if config.residual_base not in SCRIPTED_POLICIES:
            raise ValueError(
                f"residual_base must name a scripted policy {sorted(SCRIPTED_POLICIES)} for a residual frame, "
                f"got {config.residual_base!r}"
            )
        self.config = config
        self.base: ScriptedPolicy = SCRIPTED_POLICIES[config.residual_base](config.replace(residual_base="none"))
        self.bounds = residual_bounds(config)
        self._base_actions: np.ndarray | None = None

    def observe(self, observation: np.ndarray, episode_start: bool) -> None:
        """Ask the base policy for the coming slot's physical actions ``(N, 4)`` from the view's normalised
        observation (its global state, shape ``(observation_size,)``)."""
        self._base_actions = self.base.observation_actions(np.asarray(observation, dtype=float), 0, episode_start)

    @property
    def base_actions(self) -> np.ndarray:
        """The base policy's physical actions ``(I, v, phi, omega)`` for the coming slot, shape ``(N, 4)``.

        :raises RuntimeError: before the first :meth:`observe` (the env was not reset).
        """
        if self._base_actions is None:
            raise RuntimeError("the residual frame has no observation yet; call reset() first")
        return self._base_actions

    def physical(self, residual: np.ndarray) -> np.ndarray:
        """Physical actions ``(I, v, phi, omega)``, shape ``(N, 4)``, of physical residuals ``(dI, dx, dy, dz)``
        ``(N, 4)`` (-, m, m, m; clipped to :func:`~.actions.residual_bounds` first) on the base's actions of the
        slot."""
        config, base = self.config, self.base_actions
        residual = np.clip(np.asarray(residual, dtype=float), -self.bounds, self.bounds)
        dt = config.slot_s
        vx = base[:, 1] * np.cos(base[:, 2]) + residual[:, 1] / dt
        vy = base[:, 1] * np.sin(base[:, 2]) + residual[:, 2] / dt
        climb = base[:, 3] + residual[:, 3] / dt
        physical = np.empty_like(base)
        physical[:, 0] = np.clip(base[:, 0] + residual[:, 0], 0.0, 1.0)
        physical[:, 1] = np.clip(np.hypot(vx, vy), config.min_horizontal_speed_mps, config.max_horizontal_speed_mps)
        physical[:, 2] = np.arctan2(vy, vx)
        physical[:, 3] = np.clip(climb, -config.max_vertical_speed_mps, config.max_vertical_speed_mps)
        return physical

    def normalised_to_physical(self, actions: np.ndarray) -> np.ndarray:
        """Physical actions ``(N, 4)`` of normalised residual actions ``(N, 4)`` in ``[-1, 1]`` (clipped first)."""
        return self.physical(np.clip(np.asarray(actions, dtype=float), -1.0, 1.0) * self.bounds)
