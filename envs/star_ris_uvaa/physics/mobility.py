"""Gauss-Markov random mobility of the ground users (docs/modelling.md sec. 5).

Per slot, for each user:

    s_n = a s_{n-1} + (1 - a) s_mean + sqrt(1 - a^2) N(0, sigma_s^2)
    d_n = a d_{n-1} + (1 - a) d_mean + sqrt(1 - a^2) N(0, sigma_d^2)
    x_n = x_{n-1} + s_{n-1} cos(d_{n-1}) dt,   y_n = y_{n-1} + s_{n-1} sin(d_{n-1}) dt

Speeds are clipped at 0. A user crossing a region wall is reflected back inside, and its direction
and mean direction are mirrored (x wall: d -> pi - d; y wall: d -> -d).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GaussMarkovParameters:
    """Gauss-Markov parameters.

    :param memory: ``a`` in ``[0, 1]`` (1 = straight line, 0 = memoryless).
    :param mean_speed: ``s_mean`` (m/s).
    :param speed_std: ``sigma_s`` (m/s).
    :param direction_std: ``sigma_d`` (rad).
    """

    memory: float = 0.8
    mean_speed: float = 1.0
    speed_std: float = 0.5
    direction_std: float = 0.3


@dataclass
class UserMotionState:
    """State of ``U`` users: ``positions (U, 2)`` (m), ``speeds (U,)`` (m/s), ``directions (U,)`` and
    ``mean_directions (U,)`` (rad)."""

    positions: np.ndarray
    speeds: np.ndarray
    directions: np.ndarray
    mean_directions: np.ndarray


def initial_user_state(regions: np.ndarray, params: GaussMarkovParameters, rng: np.random.Generator) -> UserMotionState:
    """Users uniform in their regions, at the mean speed, with uniform directions.

    :param regions: per-user rectangles ``[[x_lo, y_lo], [x_hi, y_hi]]``, shape ``(U, 2, 2)`` (m).
    :param params: mobility parameters.
    :param rng: the generator to draw from.
    """
    low, high = regions[:, 0, :], regions[:, 1, :]
    positions = low + rng.random(low.shape) * (high - low)
    directions = rng.uniform(-np.pi, np.pi, size=len(regions))
    return UserMotionState(positions, np.full(len(regions), params.mean_speed), directions, directions.copy())


def _reflect(position: np.ndarray, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mirror coordinates back into ``[low, high]``; also return which coordinates were mirrored."""
    below, above = position < low, position > high
    reflected = np.where(below, 2.0 * low - position, np.where(above, 2.0 * high - position, position))
    return np.clip(reflected, low, high), below | above


def gauss_markov_step(
    state: UserMotionState,
    regions: np.ndarray,
    params: GaussMarkovParameters,
    dt: float,
    rng: np.random.Generator,
) -> UserMotionState:
    """Advance every user by one slot.

    :param state: current state of ``U`` users.
    :param regions: shape ``(U, 2, 2)`` (m), as in :func:`initial_user_state`.
    :param params: mobility parameters.
    :param dt: slot duration (s).
    :param rng: the generator to draw from (``2 U`` standard normals per call).
    :return: the new state (the input is not modified).
    """
    a = params.memory
    noise = rng.standard_normal((2, len(state.speeds))) * np.sqrt(1.0 - a * a)
    heading = np.stack([np.cos(state.directions), np.sin(state.directions)], axis=-1)
    moved = state.positions + (state.speeds * dt)[:, None] * heading
    positions, mirrored = _reflect(moved, regions[:, 0, :], regions[:, 1, :])
    speeds = np.maximum(a * state.speeds + (1.0 - a) * params.mean_speed + params.speed_std * noise[0], 0.0)
    directions = a * state.directions + (1.0 - a) * state.mean_directions + params.direction_std * noise[1]
    mean_directions = state.mean_directions
    if mirrored.any():
        mirror_x, mirror_y = mirrored[:, 0], mirrored[:, 1]
        directions = np.where(mirror_x, np.pi - directions, directions)
        directions = np.where(mirror_y, -directions, directions)
        mean_directions = np.where(mirror_x, np.pi - mean_directions, mean_directions)
        mean_directions = np.where(mirror_y, -mean_directions, mean_directions)
    # Directions are left unwrapped: wrapping d but not d_mean would make the AR(1) jump by 2 pi.
    return UserMotionState(positions, speeds, directions, mean_directions)
