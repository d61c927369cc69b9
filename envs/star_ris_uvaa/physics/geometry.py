"""Geometry helpers: displacements, distances, unit vectors and pairwise separations.

Positions are Cartesian coordinates in metres, shape ``(..., 3)`` unless stated otherwise.
"""

from __future__ import annotations

import numpy as np


def displacement(origin: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors and distances from ``origin`` to ``targets``.

    :param origin: point, shape ``(3,)`` (m).
    :param targets: points, shape ``(D, 3)`` (m).
    :return: ``(unit, distance)``: unit vectors shape ``(D, 3)`` (dimensionless) and distances shape
        ``(D,)`` (m). A target at the origin gets the zero vector and distance 0.
    """
    delta = np.asarray(targets, dtype=float) - np.asarray(origin, dtype=float)
    distance = np.sqrt(np.einsum("ij,ij->i", delta, delta))
    safe = np.where(distance > 0.0, distance, 1.0)
    return delta / safe[:, None], distance


def pairwise_distances(points: np.ndarray) -> np.ndarray:
    """Euclidean distance matrix of a point set.

    :param points: shape ``(N, 3)`` (m).
    :return: shape ``(N, N)`` (m), symmetric with a zero diagonal.
    """
    points = np.asarray(points, dtype=float)
    delta = points[:, None, :] - points[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))


def close_pairs(points: np.ndarray, min_separation: float) -> np.ndarray:
    """Indicator ``C[m, n] = 1`` where UAVs ``m != n`` are closer than ``min_separation`` (constraint 17f).

    :param points: shape ``(N, 3)`` (m).
    :param min_separation: ``D_min`` (m).
    :return: boolean matrix shape ``(N, N)`` with a false diagonal.
    """
    close = pairwise_distances(points) < min_separation
    np.fill_diagonal(close, False)
    return close


def hold_separation(previous: np.ndarray, proposed: np.ndarray, min_separation: float) -> tuple[np.ndarray, np.ndarray]:
    """A flight controller's separation hold for constraint 17f: a moving UAV whose proposed position is
    closer than ``min_separation`` to another UAV's (proposed or held) position stays at its previous one.

    Holding is repeated until no UAV that still moves is in a close pair (each pass holds at least one more
    UAV, so at most ``N`` passes). Starting from previous positions that satisfy 17f, the result does too;
    a pair that was already too close before the slot and does not move stays so.

    :param previous: positions before the slot, shape ``(N, 3)`` (m).
    :param proposed: positions after the move (clipped to the area), shape ``(N, 3)`` (m).
    :param min_separation: ``D_min`` (m).
    :return: ``(positions, held)``: positions shape ``(N, 3)`` (m) and the held UAVs, bool shape ``(N,)``.
    """
    previous = np.asarray(previous, dtype=float)
    positions = np.array(proposed, dtype=float)
    held = np.zeros(len(positions), dtype=bool)
    moving = np.any(positions != previous, axis=1)
    for _ in range(len(positions)):
        newly = close_pairs(positions, min_separation).any(axis=1) & moving & ~held
        if not newly.any():
            break
        held |= newly
        positions[newly] = previous[newly]
    return positions, held


def outside_box(points: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Indicator of points outside the axis-aligned box ``[low, high]`` (constraints 17c-17e).

    :param points: shape ``(N, 3)`` (m).
    :param low: lower corner, shape ``(3,)`` (m).
    :param high: upper corner, shape ``(3,)`` (m).
    :return: boolean shape ``(N,)``.
    """
    return np.any((points < low) | (points > high), axis=-1)


def cosine_similarity(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cosine of the angle between vectors, 0 where either vector is zero.

    :param a: shape ``(N, 3)``.
    :param b: shape ``(N, 3)``.
    :return: shape ``(N,)`` in ``[-1, 1]``.
    """
    norm = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
    dot = np.einsum("ij,ij->i", a, b)
    return np.where(norm > 0.0, dot / np.where(norm > 0.0, norm, 1.0), 0.0)


def spherical_unit_vectors(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Unit vectors ``(sin th cos ph, sin th sin ph, cos th)`` of eq. 3's angle convention.

    :param theta: polar angles (rad), any shape ``S``.
    :param phi: azimuth angles (rad), broadcastable to ``S``.
    :return: shape ``S + (3,)``.
    """
    theta, phi = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    sin_theta = np.sin(theta)
    return np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), np.cos(theta)], axis=-1)
