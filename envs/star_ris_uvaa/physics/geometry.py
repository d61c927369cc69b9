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
