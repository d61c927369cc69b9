"""Compiled fast path of one slot: the physics of :mod:`star_ris_uvaa.physics` fused into two numba kernels.

:func:`slot_before_ris` runs everything up to the STAR-RIS controller: the UAVs' move (clipped to
the area, constraints 17c-17e), the slot energy (eqs. 14-15), the separation hold and collisions (17f),
all from :mod:`.flight`, then the users' Gauss-Markov step, the UVAA geometry, steering, array factor
(eq. 3, or the exact model of ``array_model="exact"``) and its closed-form normalising integral
(denominator of eqs. 11-12), all from :mod:`.uvaa`, the UPA responses (eqs. 5, 9), the three link types
(eqs. 4, 6-8, 10), the RIS-independent reward terms of eq. 21 and the observation (eq. 18).
:func:`slot_after_ris` takes the controller's coefficients (eqs. 1-2) to gains (eqs. 11-12), rates
(eq. 13), the rate term and total of eq. 21 and the RIS constraints (17i-17k).

The pure numpy functions in :mod:`star_ris_uvaa.physics`, :mod:`star_ris_uvaa.scenario` and
:mod:`star_ris_uvaa.reward` remain the documented reference: every line here mirrors one there, in
the same order of operations, and ``tests/test_fast_path.py`` checks whole seeded episodes of both
paths against each other. The kernels draw no random numbers: the caller passes the slot's standard
normals, drawn from the env's generator in the reference order (``2 U`` for the Gauss-Markov step,
then ``2 (2 + 2 N_S)`` for the fading, see :func:`.layout.normals_per_slot`), then the controller
draws its own.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..physics.constants import MIN_LINK_DISTANCE_M, TWO_PI
from .flight import count_collisions, hold_separation, move_uavs
from .layout import (
    N_ROWS,
    N_USER,
    P_BANDWIDTH,
    P_BLOCKAGE,
    P_BOUND_W,
    P_DT,
    P_ENERGY_SCALE,
    P_ENERGY_W,
    P_EXACT_ARRAY,
    P_EXP_D,
    P_EXP_SU,
    P_GAIN_NUM,
    P_GEOFENCE,
    P_GM_A,
    P_GM_DIR_STD,
    P_GM_MEAN,
    P_GM_NOISE,
    P_GM_SPEED_STD,
    P_HALF_DIAG,
    P_HOLD_SEP,
    P_K,
    P_LOS_W,
    P_MIN_SEP,
    P_NLOS_W,
    P_NOISE,
    P_PENALTY_ADDS,
    P_PROX_W,
    P_PT,
    P_RATE_SCALE,
    P_RATE_W,
    P_REF,
    P_RHO,
    P_RIS_C,
    P_SNR_NUM,
    ROW_EARNS,
    ROW_ENERGY,
    ROW_SPEED,
    ROW_TERMS,
    ROW_TOTAL,
    U_DIR,
    U_MEAN_DIR,
    U_POS,
    U_SPEED,
)
from .uvaa import direction_to, exact_links, far_field_links, normalising_integral, unit_phasor, upa

__all__ = [
    "N_ROWS",
    "ROW_EARNS",
    "ROW_ENERGY",
    "ROW_SPEED",
    "ROW_TERMS",
    "ROW_TOTAL",
    "slot_after_ris",
    "slot_before_ris",
    "sum_rates_without_each_uav",
]


@numba.njit(cache=True)
def _move_users(
    users: np.ndarray, normals: np.ndarray, regions: np.ndarray, params: np.ndarray, out: np.ndarray
) -> None:
    """One Gauss-Markov step of the two users (physics.mobility.gauss_markov_step) into ``out``."""
    a, dt = params[P_GM_A], params[P_DT]
    for u in range(2):
        speed, direction = users[U_SPEED + u], users[U_DIR + u]
        mean_direction = users[U_MEAN_DIR + u]
        heading = (math.cos(direction), math.sin(direction))
        mirror_x = mirror_y = False
        for i in range(2):  # reflect at the region's walls
            moved = users[U_POS + 2 * u + i] + speed * dt * heading[i]
            low, high = regions[u, 0, i], regions[u, 1, i]
            below, above = moved < low, moved > high
            reflected = 2.0 * low - moved if below else (2.0 * high - moved if above else moved)
            out[U_POS + 2 * u + i] = min(max(reflected, low), high)
            if i == 0:
                mirror_x = below or above
            else:
                mirror_y = below or above
        noise_speed = normals[u] * params[P_GM_NOISE]
        noise_direction = normals[2 + u] * params[P_GM_NOISE]
        new_speed = a * speed + (1.0 - a) * params[P_GM_MEAN] + params[P_GM_SPEED_STD] * noise_speed
        new_direction = a * direction + (1.0 - a) * mean_direction + params[P_GM_DIR_STD] * noise_direction
        if mirror_x:  # x wall: d -> pi - d
            new_direction, mean_direction = np.pi - new_direction, np.pi - mean_direction
        if mirror_y:  # y wall: d -> -d
            new_direction, mean_direction = -new_direction, -mean_direction
        out[U_SPEED + u] = max(new_speed, 0.0)
        out[U_DIR + u] = new_direction
        out[U_MEAN_DIR + u] = mean_direction


@numba.njit(cache=True)
def _reward_terms_before_ris(
    positions: np.ndarray,
    moved: np.ndarray,
    out_of_bounds: np.ndarray,
    counts: np.ndarray,
    penalty: float,
    params: np.ndarray,
    block: np.ndarray,
) -> None:
    """The terms of eq. 21 that do not depend on the STAR-RIS (reward.reward_terms, same operations)."""
    to_ris = np.empty(3)  # q^R_m, UAV -> RIS
    to_reference = np.empty(3)  # q^xi_m, UAV -> reference point
    penalised = params[P_GEOFENCE] == 0.0  # a geofence clips the move without making the UAV infeasible
    for m in range(positions.shape[0]):
        flagged = out_of_bounds[m] and penalised  # O_m of eq. 21
        feasible = (not flagged) and counts[m] == 0  # constraints 17c-17f
        earns = feasible or params[P_PENALTY_ADDS] > 0.0
        block[ROW_EARNS, m] = 1.0 if earns else 0.0
        for i in range(3):
            to_ris[i] = params[P_RIS_C + i] - positions[m, i]
            to_reference[i] = params[P_REF + i] - positions[m, i]
        norm = math.sqrt(to_ris[0] ** 2 + to_ris[1] ** 2 + to_ris[2] ** 2) * math.sqrt(
            moved[m, 0] ** 2 + moved[m, 1] ** 2 + moved[m, 2] ** 2
        )
        dot = to_ris[0] * moved[m, 0] + to_ris[1] * moved[m, 1] + to_ris[2] * moved[m, 2]
        cosine = dot / norm if norm > 0.0 else 0.0
        distance = math.sqrt(to_reference[0] ** 2 + to_reference[1] ** 2 + to_reference[2] ** 2)
        energy_term = -params[P_ENERGY_W] * block[ROW_ENERGY, m] / params[P_ENERGY_SCALE]
        block[ROW_TERMS + 1, m] = energy_term if earns else 0.0
        block[ROW_TERMS + 2, m] = params[P_PROX_W] * cosine if earns else 0.0
        block[ROW_TERMS + 3, m] = -params[P_BOUND_W] * distance / params[P_HALF_DIAG] if earns else 0.0
        block[ROW_TERMS + 4, m] = -penalty * (1.0 if flagged else 0.0)
        block[ROW_TERMS + 5, m] = -penalty * float(counts[m])


@numba.njit(cache=True)
def _channels(
    positions: np.ndarray,
    currents: np.ndarray,
    users: np.ndarray,
    normals: np.ndarray,
    rows: int,
    cols: int,
    steer: bool,
    params: np.ndarray,
    cascade: np.ndarray,
    direct: np.ndarray,
) -> tuple[float, float]:
    """Eqs. 3-12 of one slot up to the controller (scenario.Scenario.radio_slot); returns ``(snr_scale, integral)``."""
    n = positions.shape[0]
    centre = np.zeros(3)
    for m in range(n):
        for i in range(3):
            centre[i] += positions[m, i]
    for i in range(3):
        centre[i] /= n
    relative = np.empty((n, 3))
    for m in range(n):
        for i in range(3):
            relative[m, i] = positions[m, i] - centre[i]
    # Targets seen from the UVAA centre: the RIS, user K, user J (z = 0); seen from the RIS: the UVAA centre, K, J.
    targets = np.zeros((3, 3))
    targets[0, :] = params[P_RIS_C : P_RIS_C + 3]
    for u in range(2):
        targets[1 + u, 0], targets[1 + u, 1] = users[U_POS + 2 * u], users[U_POS + 2 * u + 1]
    uvaa_dirs, uvaa_dist = np.empty((3, 3)), np.empty(3)
    ris_dirs, ris_dist = np.empty((3, 3)), np.empty(3)
    for d in range(3):
        uvaa_dist[d] = direction_to(centre, targets[d], uvaa_dirs[d])
    ris_dist[0] = direction_to(targets[0], centre, ris_dirs[0])
    for d in range(1, 3):
        ris_dist[d] = direction_to(targets[0], targets[d], ris_dirs[d])
    n_s = rows * cols
    response = np.empty(n_s, dtype=np.complex128)
    excitations = np.empty(n, dtype=np.complex128)
    af_users = np.empty(2, dtype=np.complex128)
    uvaa_ris = np.empty(n_s, dtype=np.complex128)  # UVAA -> RIS LoS (eq. 4)
    if params[P_EXACT_ARRAY] > 0.0:
        exact_links(positions, currents, targets, uvaa_dist, rows, cols, steer, params, excitations, af_users, uvaa_ris)
    else:
        upa(ris_dirs[0], rows, cols, params, response)
        far_field_links(
            relative, currents, uvaa_dirs, uvaa_dist, response, steer, params, excitations, af_users, uvaa_ris
        )
    integral = normalising_integral(excitations, relative, params[P_K])
    # Links: UVAA -> users Rayleigh (eqs. 6-7), RIS -> users Rician (eqs. 8, 10).
    rho = params[P_RHO]
    for u in range(2):
        fading = complex(normals[4 + 2 * u] * math.sqrt(0.5), normals[5 + 2 * u] * math.sqrt(0.5))
        amplitude = math.sqrt(rho * math.pow(max(uvaa_dist[1 + u], MIN_LINK_DISTANCE_M), -params[P_EXP_D]))
        direct[u] = af_users[u] * amplitude * fading * params[P_BLOCKAGE]
        upa(ris_dirs[1 + u], rows, cols, params, response)
        amplitude = math.sqrt(rho * math.pow(max(ris_dist[1 + u], MIN_LINK_DISTANCE_M), -params[P_EXP_SU]))
        offset = 8 + 2 * n_s * u
        for s in range(n_s):
            nlos = complex(normals[offset + 2 * s] * math.sqrt(0.5), normals[offset + 2 * s + 1] * math.sqrt(0.5))
            link = amplitude * (params[P_LOS_W] * response[s] + params[P_NLOS_W] * nlos)
            cascade[u, s] = uvaa_ris[s] * link
    snr_scale = params[P_SNR_NUM] / integral if integral > 0.0 else 0.0
    return snr_scale, integral


@numba.njit(cache=True)
def slot_before_ris(
    actions: np.ndarray,
    positions: np.ndarray,
    previous_speed: np.ndarray,
    users: np.ndarray,
    normals: np.ndarray,
    regions: np.ndarray,
    params: np.ndarray,
    obs_mid: np.ndarray,
    obs_half: np.ndarray,
    rows: int,
    cols: int,
    steer: bool,
    penalty: float,
) -> tuple:
    """Everything of one slot that precedes the STAR-RIS controller.

    :param actions: physical actions ``(I_m, v_m, phi_m, omega_m)``, shape ``(N, 4)`` (finite; clipped here).
    :param positions: UAV positions, shape ``(N, 3)`` (m).
    :param previous_speed: 3D speeds of the previous slot, shape ``(N,)`` (m/s).
    :param users: users' state ``[x_K, y_K, x_J, y_J, s_K, s_J, d_K, d_J, dbar_K, dbar_J]`` (m, m/s, rad).
    :param normals: the slot's standard normals, shape ``(normals_per_slot(N_S),)``.
    :param regions: users' rectangles, shape ``(2, 2, 2)`` (m).
    :param params: constants, shape ``(N_PARAMS,)`` (see :class:`FastSlot`).
    :param obs_mid: observation centre, shape ``(3 N + 4,)``; ``obs_half``: half-widths, same shape.
    :param rows: ``N_S^R``; ``cols``: ``N_S^C``.
    :param steer: steer the UVAA toward the RIS (``steering == "ris"``).
    :param penalty: ``eps_i`` of eq. 21 for this slot.
    :return: ``(positions (N, 3), excitation weights I_m as flown (N,), block (N_ROWS, N), collisions (N,) int64,
        out_of_bounds (N,) bool, separation held (N,) bool, users (N_USER,), cascade (2, N_S) complex,
        direct (2,) complex,
        observation (3 N + 4,) float32, snr_scale, normalising integral,
        (constraint 17b holds, 17c-17e hold, 17f holds))``.
    """
    n = positions.shape[0]
    new_positions = np.empty((n, 3))
    moved = np.empty((n, 3))
    block = np.empty((N_ROWS, n))
    out_of_bounds = np.empty(n, dtype=np.bool_)
    currents = np.empty(n)
    excitation_ok = move_uavs(
        actions, positions, previous_speed, params, new_positions, moved, block, out_of_bounds, currents
    )
    held = np.zeros(n, dtype=np.bool_)
    if params[P_HOLD_SEP] > 0.0:
        hold_separation(positions, previous_speed, params, new_positions, moved, block, held)
    collisions = np.empty(n, dtype=np.int64)
    count_collisions(new_positions, params[P_MIN_SEP], collisions)
    new_users = np.empty(N_USER)
    _move_users(users, normals, regions, params, new_users)
    _reward_terms_before_ris(new_positions, moved, out_of_bounds, collisions, penalty, params, block)
    cascade = np.empty((2, rows * cols), dtype=np.complex128)
    direct = np.empty(2, dtype=np.complex128)
    snr_scale, integral = _channels(
        new_positions, currents, new_users, normals, rows, cols, steer, params, cascade, direct
    )
    observation = np.empty(3 * n + 4, dtype=np.float32)
    for i in range(3 * n + 4):  # eq. 18, normalised: clip((raw - mid) / half, -1, 1) as float32
        raw = new_positions[i // 3, i % 3] if i < 3 * n else new_users[U_POS + i - 3 * n]
        observation[i] = np.float32(min(max((raw - obs_mid[i]) / obs_half[i], -1.0), 1.0))
    flags = (excitation_ok, not out_of_bounds.any(), not collisions.any())
    return (
        new_positions,
        currents,
        block,
        collisions,
        out_of_bounds,
        held,
        new_users,
        cascade,
        direct,
        observation,
        snr_scale,
        integral,
        flags,
    )


@numba.njit(cache=True)
def slot_after_ris(
    cascade: np.ndarray,
    direct: np.ndarray,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
    integral: float,
    params: np.ndarray,
    block: np.ndarray,
) -> tuple[float, float, bool, bool, float]:
    """Gains, rates and the rate-dependent reward terms once the controller has chosen eqs. 1-2.

    :param cascade: ``c_{U,s}``, complex shape ``(2, N_S)``; ``direct``: ``h_MU``, complex shape ``(2,)``.
    :param split: ``a^R_s``, shape ``(N_S,)``; ``phase_r``, ``phase_t``: ``theta^R_s``, ``theta^T_s`` (rad).
    :param integral: the normalising integral of eqs. 11-12.
    :param params: constants, shape ``(N_PARAMS,)``.
    :param block: the per-UAV block of :func:`slot_before_ris`; its rate and total rows are written.
    :return: ``(R_K, R_J)`` (bit/s), whether the phases lie in ``[0, 2 pi)`` (17i), whether the splits lie
        in ``[0, 1]`` (17j-17k), and the mean split.
    """
    n_s = split.shape[0]
    phases_ok, split_ok, split_sum = True, True, 0.0
    for s in range(n_s):
        a = split[s]
        phases_ok = phases_ok and 0.0 <= phase_r[s] < TWO_PI and 0.0 <= phase_t[s] < TWO_PI
        split_ok = split_ok and 0.0 <= a <= 1.0
        split_sum += a
    rates = _user_rates(cascade, direct, split, phase_r, phase_t, integral, params)
    rate_term = params[P_RATE_W] * (rates[0] + rates[1]) / params[P_RATE_SCALE]
    for m in range(block.shape[1]):
        block[ROW_TERMS, m] = rate_term if block[ROW_EARNS, m] > 0.0 else 0.0
        total = block[ROW_TERMS, m] + block[ROW_TERMS + 1, m]
        for row in range(2, 6):
            total += block[ROW_TERMS + row, m]
        block[ROW_TOTAL, m] = total
    return rates[0], rates[1], phases_ok, split_ok, split_sum / n_s


@numba.njit(cache=True)
def _user_rates(
    cascade: np.ndarray,
    direct: np.ndarray,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
    integral: float,
    params: np.ndarray,
) -> np.ndarray:
    """``(R_K, R_J)`` (bit/s) under the STAR-RIS coefficients of eqs. 1-2 (gains of eqs. 11-12, rates of eq. 13)."""
    sum_k, sum_j = 0j, 0j
    for s in range(split.shape[0]):
        a = split[s]
        sum_k += cascade[0, s] * (math.sqrt(a) * unit_phasor(phase_r[s]))  # Theta^R (eq. 1)
        sum_j += cascade[1, s] * (math.sqrt(1.0 - a) * unit_phasor(phase_t[s]))  # Theta^T (eq. 2)
    rates = np.empty(2)
    for u, received in enumerate((direct[0] + sum_k, direct[1] + sum_j)):
        gain = 0.0
        if integral > 0.0:  # eqs. 11-12
            gain = params[P_GAIN_NUM] * abs(received) ** 2 / integral
        rates[u] = params[P_BANDWIDTH] * math.log2(1.0 + params[P_PT] * gain / params[P_NOISE])  # eq. 13
    return rates


@numba.njit(cache=True)
def sum_rates_without_each_uav(
    positions: np.ndarray,
    currents: np.ndarray,
    users: np.ndarray,
    normals: np.ndarray,
    rows: int,
    cols: int,
    steer: bool,
    params: np.ndarray,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
) -> np.ndarray:
    """``R_-m`` of the difference rewards (reward.difference_rewards; scenario.Scenario.sum_rates_without_each_uav):
    the slot's sum rate with UAV m's excitation weight at 0, for each m, the UAVs where they are, the slot's
    fading (``normals``) and its STAR-RIS coefficients held.

    :param positions: UAV positions after the move, shape ``(N, 3)`` (m); ``currents``: ``I_m``, shape ``(N,)``.
    :param users: the users' state after their move, shape ``(N_USER,)``; ``normals``: the slot's standard normals.
    :param rows: ``N_S^R``; ``cols``: ``N_S^C``; ``steer``: steer the UVAA toward the RIS.
    :param params: constants, shape ``(N_PARAMS,)``.
    :param split: ``a^R_s``, shape ``(N_S,)``; ``phase_r``, ``phase_t``: ``theta^R_s``, ``theta^T_s`` (rad).
    :return: shape ``(N,)`` (bit/s).
    """
    n = positions.shape[0]
    sums = np.empty(n)
    silenced = currents.copy()
    cascade = np.empty((2, rows * cols), dtype=np.complex128)
    direct = np.empty(2, dtype=np.complex128)
    for m in range(n):
        silenced[m] = 0.0
        _, integral = _channels(positions, silenced, users, normals, rows, cols, steer, params, cascade, direct)
        rates = _user_rates(cascade, direct, split, phase_r, phase_t, integral, params)
        sums[m] = rates[0] + rates[1]
        silenced[m] = currents[m]
    return sums
