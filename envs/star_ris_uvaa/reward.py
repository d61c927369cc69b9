"""Per-UAV reward of eq. 21 as a dict of named terms.

For a feasible UAV (inside the area, no UAV closer than ``D_min``; constraints 17c-17f):

    r_m = eta_m + zeta_1 cos(q_R, z) - zeta_2 ||q_xi|| / h,   eta_m = lambda_1 R / R_0 - lambda_2 E_m / E_0   (eq. 16)

and otherwise ``r_m = -(eps_1 O_m + eps_2 sum_m' C_mm')`` (with ``penalties_add`` the penalties are
added to the first case instead) with the growing weights
``eps_i = eps + (1 - eps) min(t / t_max, 1)``. Normalisation (documented choices): ``R_0 =
rate_scale_bps`` (1 Mbit/s), ``E_0 = energy_scale_j`` (the hover energy of one slot, ``P(0) dt``, by
default) and ``h`` the half-diagonal of the flight area, so that every term is of order one.
The terms that do not apply to a UAV are zero, so the terms always sum to the reward.
"""

from __future__ import annotations

import numpy as np

from .physics.geometry import cosine_similarity

TERM_NAMES = ("rate", "energy", "ris_proximity", "boundary", "out_of_bounds_penalty", "collision_penalty")


def penalty_weight(epsilon: float, slot: int, ramp_slots: int) -> float:
    """``eps_i = eps + (1 - eps) min(t / t_max, 1)`` of eq. 21."""
    return epsilon + (1.0 - epsilon) * min(slot / max(ramp_slots, 1), 1.0)


def reward_terms(
    *,
    sum_rate_bps: float,
    energy_j: np.ndarray,
    positions: np.ndarray,
    displacements: np.ndarray,
    out_of_bounds: np.ndarray,
    collision_counts: np.ndarray,
    ris_center: np.ndarray,
    reference_point: np.ndarray,
    area_half_diagonal: float,
    slot: int,
    rate_weight: float,
    energy_weight: float,
    rate_scale_bps: float,
    energy_scale_j: float,
    proximity_weight: float,
    boundary_weight: float,
    penalty_epsilon: float,
    penalty_ramp_slots: int,
    penalties_add: bool = False,
    penalise_out_of_bounds: bool = True,
) -> dict[str, np.ndarray]:
    """Named reward terms of eq. 21, each of shape ``(N,)``.

    :param sum_rate_bps: system rate ``R`` of the slot (bit/s).
    :param energy_j: ``E_m`` of the slot, shape ``(N,)`` (J).
    :param positions: UAV positions after the move, shape ``(N, 3)`` (m).
    :param displacements: ``z_m``, the UAV displacements of the slot, shape ``(N, 3)`` (m).
    :param out_of_bounds: ``O_m``, shape ``(N,)`` bool.
    :param collision_counts: ``sum_m' C_mm'``, shape ``(N,)`` int.
    :param ris_center: STAR-RIS centre, shape ``(3,)`` (m).
    :param reference_point: ``xi``, shape ``(3,)`` (m).
    :param area_half_diagonal: ``h`` (m).
    :param slot: ``t``, the index of this slot in the episode, 1 .. L (so ``eps_i`` reaches 1 at ``t = t_max``).
    :param penalties_add: ``False`` (eq. 21 as written): an infeasible UAV gets only the penalties;
        ``True`` (``infeasible_reward="add"``): it keeps eta and the guidance terms, and the penalties are added.
    :param penalise_out_of_bounds: ``True`` (eq. 21 as written): ``O_m`` makes the UAV infeasible and costs
        ``eps_1``; ``False`` (``area_constraint="geofence"``): the move was clipped to the area by the flight
        controller, and ``out_of_bounds`` neither costs nor makes the UAV infeasible.
    :return: dict with :data:`TERM_NAMES` keys and ``"total"``.
    """
    flagged = out_of_bounds if penalise_out_of_bounds else np.zeros_like(out_of_bounds)  # O_m
    feasible = ~flagged & (collision_counts == 0)
    earns = np.ones_like(feasible) if penalties_add else feasible  # who gets eq. 21's first case
    rate_term = np.full(energy_j.shape, rate_weight * sum_rate_bps / rate_scale_bps)
    energy_term = -energy_weight * energy_j / energy_scale_j
    to_ris = ris_center - positions
    proximity = proximity_weight * cosine_similarity(to_ris, displacements)
    to_reference = np.linalg.norm(reference_point - positions, axis=-1)
    boundary = -boundary_weight * to_reference / area_half_diagonal
    weight = penalty_weight(penalty_epsilon, slot, penalty_ramp_slots)
    zero = np.zeros(energy_j.shape)
    terms = {
        "rate": np.where(earns, rate_term, zero),
        "energy": np.where(earns, energy_term, zero),
        "ris_proximity": np.where(earns, proximity, zero),
        "boundary": np.where(earns, boundary, zero),
        "out_of_bounds_penalty": -weight * flagged.astype(float),
        "collision_penalty": -weight * collision_counts.astype(float),
    }
    terms["total"] = np.sum([terms[name] for name in TERM_NAMES], axis=0)
    return terms


def difference_rewards(
    total: np.ndarray, rate_term: np.ndarray, sum_rate_bps: float, rates_without_bps: np.ndarray
) -> np.ndarray:
    """Each UAV's difference reward (Wolpert and Tumer's wonderful-life utility): eq. 21's reward with the
    rate term ``lambda_1 R / R_0`` replaced by ``lambda_1 (R - R_-m) / R_0``.

    ``R_-m`` is the sum rate of the same slot with UAV m's excitation weight at 0, the UAVs where they are,
    the same fading and the STAR-RIS configuration held: UAV m's own contribution to the rate, which eq. 21's
    shared term buries under the other UAVs' moves. A UAV that does not earn eq. 21's first case has a zero
    rate term and keeps its reward.

    :param total: eq. 21's per-UAV rewards ``r_m``, shape ``(N,)``.
    :param rate_term: their rate terms ``lambda_1 R / R_0`` (0 where a UAV does not earn it), shape ``(N,)``.
    :param sum_rate_bps: ``R``, the slot's sum rate (bit/s).
    :param rates_without_bps: ``R_-m``, shape ``(N,)`` (bit/s).
    :return: shape ``(N,)``.
    """
    if sum_rate_bps <= 0.0:  # no rate, no rate term to share out
        return np.asarray(total, dtype=float).copy()
    return total - rate_term * (np.asarray(rates_without_bps, dtype=float) / sum_rate_bps)
