"""The UAV action of eq. 19: physical bounds, and the normalised ``[-1, 1]`` joint action of the learners.

Physically each UAV ``m`` picks ``(I_m, v_m, phi_m, omega_m)``: excitation weight, horizontal speed (m/s),
heading (rad, from +x) and vertical speed (m/s); that is what the simulator core and the PettingZoo view
take. The centralised view's joint action is agent-major, four components in ``[-1, 1]`` per UAV, read in
one of two frames (``horizontal_action``):

- ``"polar"`` (eq. 19 as written): ``(I, v, phi, omega)``, each mapped affinely onto its bounds, e.g.
  ``v = v_min + (a + 1) / 2 (v_max - v_min)``.
- ``"cartesian"``: ``(I, v_x, v_y, omega)`` with ``(v_x, v_y) = v_max (a_1, a_2)``; the horizontal speed is
  ``|(v_x, v_y)|`` clipped to ``[v_min, v_max]`` and the heading ``atan2(v_y, v_x)``. Hovering is the
  centre of the action box instead of a corner, and there is no wrap-around at ``phi = +-pi``.
"""

from __future__ import annotations

import numpy as np

from .config import ScenarioConfig

__all__ = ["normalised_to_physical", "physical_action_bounds", "physical_to_normalised"]


def physical_action_bounds(config: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-UAV physical action bounds of eq. 19, each shape ``(N, 4)``: (``I_m``, horizontal speed (m/s),
    heading (rad), vertical speed (m/s))."""
    n = config.n_uavs
    low = np.tile([0.0, config.min_horizontal_speed_mps, -np.pi, -config.max_vertical_speed_mps], (n, 1))
    high = np.tile([1.0, config.max_horizontal_speed_mps, np.pi, config.max_vertical_speed_mps], (n, 1))
    return low, high


def normalised_to_physical(actions: np.ndarray, config: ScenarioConfig) -> np.ndarray:
    """Normalised per-UAV actions ``(..., N, 4)`` in ``[-1, 1]`` (clipped first) to physical ``(..., N, 4)``."""
    low, high = physical_action_bounds(config)
    scaled = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)
    physical = low + (scaled + 1.0) * 0.5 * (high - low)
    if config.horizontal_action == "cartesian":
        v_max = config.max_horizontal_speed_mps
        vx, vy = v_max * scaled[..., 1], v_max * scaled[..., 2]
        physical[..., 1] = np.clip(np.hypot(vx, vy), config.min_horizontal_speed_mps, v_max)
        physical[..., 2] = np.arctan2(vy, vx)
    return physical


def physical_to_normalised(physical: np.ndarray, config: ScenarioConfig) -> np.ndarray:
    """Physical per-UAV actions ``(..., N, 4)`` (clipped to their bounds) to normalised ``(..., N, 4)``.

    The inverse of :func:`normalised_to_physical` inside the bounds (in the Cartesian frame, speeds up to
    ``v_max`` in any heading).
    """
    low, high = physical_action_bounds(config)
    clipped = np.clip(np.asarray(physical, dtype=float), low, high)
    normalised = 2.0 * (clipped - low) / (high - low) - 1.0
    if config.horizontal_action == "cartesian":
        ratio = clipped[..., 1] / config.max_horizontal_speed_mps if config.max_horizontal_speed_mps > 0 else 0.0
        normalised[..., 1] = ratio * np.cos(clipped[..., 2])
        normalised[..., 2] = ratio * np.sin(clipped[..., 2])
    return np.clip(normalised, -1.0, 1.0)
