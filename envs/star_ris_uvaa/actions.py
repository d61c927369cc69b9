"""The UAV action of eq. 19: physical bounds, and the normalised ``[-1, 1]`` actions of the learners.

Physically each UAV ``m`` picks ``(I_m, v_m, phi_m, omega_m)``: excitation weight, horizontal speed (m/s),
heading (rad, from +x) and vertical speed (m/s); that is what the simulator core takes. The centralised
view's joint action is agent-major, four components in ``[-1, 1]`` per UAV, read in one of two frames
(``horizontal_action``):

- ``"polar"`` (eq. 19 as written): ``(I, v, phi, omega)``, each mapped affinely onto its bounds, e.g.
  ``v = v_min + (a + 1) / 2 (v_max - v_min)``.
- ``"cartesian"``: ``(I, v_x, v_y, omega)`` with ``(v_x, v_y) = v_max r^(p - 1) (a_1, a_2)``, ``r = |(a_1,
  a_2)|``, and ``omega = omega_max |a_3|^(p - 1) a_3`` (``p = velocity_exponent``; ``p = 1``: linear); the
  horizontal speed is ``|(v_x, v_y)|`` clipped to ``[v_min, v_max]`` and the heading ``atan2(v_y, v_x)``.
  Hovering is the centre of the action box instead of a corner, and there is no wrap-around at ``phi = +-pi``;
  with ``p > 1`` actions near the centre move the UAV by millimetres to centimetres per slot.

The PettingZoo views (:func:`agent_action_bounds`, :func:`agent_actions_to_physical`) take one UAV's action
either in the same normalised block (``normalised_actions=True``) or in physical units in the same frame:
``(I, v, phi, omega)`` (polar, eq. 19 itself) or ``(I, v_x, v_y, omega)`` with ``v_x, v_y`` in
``[-v_max, v_max]`` m/s (Cartesian; speed and heading taken as above).
"""

from __future__ import annotations

import numpy as np

from .config import ScenarioConfig

__all__ = [
    "agent_action_bounds",
    "agent_actions_to_physical",
    "normalised_to_physical",
    "physical_action_bounds",
    "physical_to_normalised",
    "residual_bounds",
]


def _uav_bounds(config: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """One UAV's physical action bounds of eq. 19, each shape ``(4,)``."""
    low = np.array([0.0, config.min_horizontal_speed_mps, -np.pi, -config.max_vertical_speed_mps])
    high = np.array([1.0, config.max_horizontal_speed_mps, np.pi, config.max_vertical_speed_mps])
    return low, high


def physical_action_bounds(config: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    """Per-UAV physical action bounds of eq. 19, each shape ``(N, 4)``: (``I_m``, horizontal speed (m/s),
    heading (rad), vertical speed (m/s))."""
    low, high = _uav_bounds(config)
    n = config.n_uavs
    return np.tile(low, (n, 1)), np.tile(high, (n, 1))


def normalised_to_physical(actions: np.ndarray, config: ScenarioConfig) -> np.ndarray:
    """Normalised per-UAV actions ``(..., N, 4)`` in ``[-1, 1]`` (clipped first) to physical ``(..., N, 4)``."""
    low, high = _uav_bounds(config)
    scaled = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)
    physical = low + (scaled + 1.0) * 0.5 * (high - low)
    if config.horizontal_action == "cartesian":
        v_max, exponent = config.max_horizontal_speed_mps, config.velocity_exponent
        gain = v_max
        if exponent != 1.0:
            gain = v_max * np.hypot(scaled[..., 1], scaled[..., 2]) ** (exponent - 1.0)
            physical[..., 3] = (
                config.max_vertical_speed_mps * np.abs(scaled[..., 3]) ** (exponent - 1.0) * scaled[..., 3]
            )
        _fly_velocity(physical, gain * scaled[..., 1], gain * scaled[..., 2], config)
    return physical


def _fly_velocity(physical: np.ndarray, vx: np.ndarray, vy: np.ndarray, config: ScenarioConfig) -> None:
    """Write the speed ``|(v_x, v_y)|`` (clipped to ``[v_min, v_max]``) and heading ``atan2(v_y, v_x)`` of the
    horizontal velocity ``(vx, vy)`` (m/s, each shape ``(...)``) into ``physical[..., 1:3]`` (shape ``(..., 4)``)."""
    speed = np.minimum(np.hypot(vx, vy), config.max_horizontal_speed_mps)
    np.maximum(speed, config.min_horizontal_speed_mps, out=physical[..., 1])  # np.clip, without its overhead
    physical[..., 2] = np.arctan2(vy, vx)


def residual_bounds(config: ScenarioConfig) -> np.ndarray:
    """The largest residual of one UAV in a residual frame (:mod:`star_ris_uvaa.residual`),
    ``(residual_excitation, d, d, d)`` with ``d = residual_offset_m``, shape ``(4,)`` (-, m, m, m)."""
    offset = config.residual_offset_m
    return np.array([config.residual_excitation, offset, offset, offset])


def agent_action_bounds(config: ScenarioConfig, normalised: bool) -> tuple[np.ndarray, np.ndarray]:
    """One UAV's action bounds in the PettingZoo views, each shape ``(4,)``.

    :param config: the scenario (its ``horizontal_action`` frame and speed bounds).
    :param normalised: ``[-1, 1]`` in every component (the centralised view's per-UAV block); otherwise
        physical: ``(I, v (m/s), phi (rad), omega (m/s))`` in the polar frame, ``(I, v_x (m/s), v_y (m/s),
        omega (m/s))`` with ``|v_x|, |v_y| <= v_max`` in the Cartesian one; in a residual frame
        (``residual_base``, :mod:`star_ris_uvaa.residual`) the residual ``(dI, dx, dy, dz)`` within
        ``+-(residual_excitation, residual_offset_m, residual_offset_m, residual_offset_m)`` (-, m, m, m).
    """
    if normalised:
        return -np.ones(4), np.ones(4)
    if config.residual_base != "none":
        high = residual_bounds(config)
        return -high, high
    low, high = _uav_bounds(config)
    if config.horizontal_action == "cartesian":
        v_max = config.max_horizontal_speed_mps
        low[1:3], high[1:3] = -v_max, v_max
    return low, high


def agent_actions_to_physical(actions: np.ndarray, config: ScenarioConfig, normalised: bool) -> np.ndarray:
    """Per-UAV actions of the PettingZoo views, shape ``(N, 4)`` (finite), to physical ``(I, v, phi, omega)``.

    :param actions: in the frame of :func:`agent_action_bounds`; finite out-of-range values are clipped (here
        the Cartesian velocity components, by the simulator the rest).
    :param config: the scenario.
    :param normalised: whether ``actions`` are normalised to ``[-1, 1]``.
    :return: shape ``(N, 4)``; in the physical polar frame ``actions`` itself.
    """
    if normalised:
        return normalised_to_physical(actions, config)
    if config.horizontal_action == "polar":
        return actions
    v_max = config.max_horizontal_speed_mps
    physical = np.array(actions, dtype=float)
    velocity = np.minimum(physical[:, 1:3], v_max)
    np.maximum(velocity, -v_max, out=velocity)
    _fly_velocity(physical, velocity[:, 0], velocity[:, 1], config)
    return physical


def physical_to_normalised(physical: np.ndarray, config: ScenarioConfig) -> np.ndarray:
    """Physical per-UAV actions ``(..., N, 4)`` (clipped to their bounds) to normalised ``(..., N, 4)``.

    The inverse of :func:`normalised_to_physical` inside the bounds (in the Cartesian frame, speeds up to
    ``v_max`` in any heading, through the ``1 / velocity_exponent`` power).
    """
    low, high = _uav_bounds(config)
    clipped = np.clip(np.asarray(physical, dtype=float), low, high)
    normalised = 2.0 * (clipped - low) / (high - low) - 1.0
    if config.horizontal_action == "cartesian":
        ratio = clipped[..., 1] / config.max_horizontal_speed_mps if config.max_horizontal_speed_mps > 0 else 0.0
        inverse = 1.0 / config.velocity_exponent
        length = np.power(ratio, inverse)
        normalised[..., 1] = length * np.cos(clipped[..., 2])
        normalised[..., 2] = length * np.sin(clipped[..., 2])
        if config.velocity_exponent != 1.0:
            normalised[..., 3] = np.sign(normalised[..., 3]) * np.abs(normalised[..., 3]) ** inverse
    return np.clip(normalised, -1.0, 1.0)
