"""Compiled UVAA radiation of one slot: the array's links to the STAR-RIS and the users under either array model.

:func:`far_field_links` is eq. 3 with its steering (reference: ``Scenario._far_field_uvaa_links`` and
:mod:`star_ris_uvaa.physics.array`), :func:`exact_links` the exact spherical-wave model (reference:
``Scenario._exact_uvaa_links`` and :mod:`star_ris_uvaa.physics.nearfield`), :func:`normalising_integral`
the closed form of the denominator of eqs. 11-12 shared by both. Each mirrors its reference operation for
operation; ``tests/test_fast_path.py`` and ``tests/test_physics_nearfield.py`` hold them together.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..physics.constants import MIN_LINK_DISTANCE_M
from .layout import P_COL_AX, P_EXP_D, P_EXP_MS, P_K, P_RHO, P_ROW_AX, P_SPACING


@numba.njit(cache=True)
def unit_phasor(angle: float) -> complex:
    """``exp(j angle)`` (numpy's complex exp of a zero real part returns exactly ``cos + j sin``)."""
    return complex(math.cos(angle), math.sin(angle))


@numba.njit(cache=True)
def direction_to(origin: np.ndarray, target: np.ndarray, unit: np.ndarray) -> float:
    """:func:`~star_ris_uvaa.physics.geometry.displacement` for one target: writes the unit vector, returns the
    distance (m)."""
    d0, d1, d2 = target[0] - origin[0], target[1] - origin[1], target[2] - origin[2]
    distance = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    safe = distance if distance > 0.0 else 1.0
    unit[0], unit[1], unit[2] = d0 / safe, d1 / safe, d2 / safe
    return distance


@numba.njit(cache=True)
def upa(direction: np.ndarray, rows: int, cols: int, params: np.ndarray, out: np.ndarray) -> None:
    """UPA response of eqs. 5 and 9 (physics.ris.upa_response) toward ``direction``: row factor (x) column factor."""
    row_axis, col_axis = params[P_ROW_AX : P_ROW_AX + 3], params[P_COL_AX : P_COL_AX + 3]
    cos_row = direction[0] * row_axis[0] + direction[1] * row_axis[1] + direction[2] * row_axis[2]
    cos_col = direction[0] * col_axis[0] + direction[1] * col_axis[1] + direction[2] * col_axis[2]
    step = -params[P_K] * params[P_SPACING]
    col_factor = np.empty(cols, dtype=np.complex128)
    for q in range(cols):
        col_factor[q] = unit_phasor(step * (cos_col * q))
    for r in range(rows):
        row_factor = unit_phasor(step * (cos_row * r))
        for q in range(cols):
            out[r * cols + q] = row_factor * col_factor[q]


@numba.njit(cache=True)
def far_field_links(
    relative: np.ndarray,
    currents: np.ndarray,
    uvaa_dirs: np.ndarray,
    uvaa_dist: np.ndarray,
    ris_response: np.ndarray,
    steer: bool,
    params: np.ndarray,
    excitations: np.ndarray,
    af_users: np.ndarray,
    uvaa_ris: np.ndarray,
) -> None:
    """Eqs. 3-4: writes the excitations ``(N,)``, ``AF`` toward the two users ``(2,)`` and ``h_MS`` ``(N_S,)``.

    :param relative: UAV positions relative to their centre, shape ``(N, 3)`` (m).
    :param currents: ``I_m``, shape ``(N,)``.
    :param uvaa_dirs: unit vectors from the centre to the RIS, user K and user J, shape ``(3, 3)``.
    :param uvaa_dist: their distances, shape ``(3,)`` (m).
    :param ris_response: UPA response toward the centre, complex shape ``(N_S,)``.
    :param steer: ``Psi_m = -k u_RIS . p_m`` (docs/modelling.md sec. 3), else ``Psi_m = 0``.
    :param params: the constant vector of :class:`.layout.FastSlot`.
    """
    n, k = relative.shape[0], params[P_K]
    for m in range(n):
        psi = 0.0
        if steer:
            psi = -k * (
                relative[m, 0] * uvaa_dirs[0, 0] + relative[m, 1] * uvaa_dirs[0, 1] + relative[m, 2] * uvaa_dirs[0, 2]
            )
        excitations[m] = currents[m] * unit_phasor(psi)
    af = np.zeros(3, dtype=np.complex128)
    for d in range(3):
        for m in range(n):
            phase = k * (
                uvaa_dirs[d, 0] * relative[m, 0] + uvaa_dirs[d, 1] * relative[m, 1] + uvaa_dirs[d, 2] * relative[m, 2]
            )
            af[d] += unit_phasor(phase) * excitations[m]
    af_users[0], af_users[1] = af[1], af[2]
    scale = af[0] * math.sqrt(params[P_RHO] * math.pow(max(uvaa_dist[0], MIN_LINK_DISTANCE_M), -params[P_EXP_MS]))
    for s in range(uvaa_ris.shape[0]):
        uvaa_ris[s] = scale * ris_response[s]


@numba.njit(cache=True)
def exact_links(
    positions: np.ndarray,
    currents: np.ndarray,
    receivers: np.ndarray,
    uvaa_dist: np.ndarray,
    rows: int,
    cols: int,
    steer: bool,
    params: np.ndarray,
    excitations: np.ndarray,
    af_users: np.ndarray,
    uvaa_ris: np.ndarray,
) -> None:
    """The exact model (docs/modelling.md sec. 3): writes the excitations ``(N,)``, the exact array factor
    toward the two users ``(2,)`` and ``h_MS = sqrt(rho d_0^-alpha) sum_m w_m a(u_m)`` ``(N_S,)``.

    :param positions: absolute UAV positions, shape ``(N, 3)`` (m).
    :param currents: ``I_m``, shape ``(N,)``.
    :param receivers: the RIS centre, user K and user J, shape ``(3, 3)`` (m).
    :param uvaa_dist: the UVAA centre's distances to them, ``d_0``, shape ``(3,)`` (m).
    :param rows: ``N_S^R``; ``cols``: ``N_S^C``.
    :param steer: co-phase every UAV's exact path at the RIS, ``Psi_m = k (d_m,S - d_0,S)``, else ``Psi_m = 0``.
    :param params: the constant vector of :class:`.layout.FastSlot`.
    """
    n, k = positions.shape[0], params[P_K]
    distance = np.empty((3, n))
    for d in range(3):
        for m in range(n):
            d0 = positions[m, 0] - receivers[d, 0]
            d1 = positions[m, 1] - receivers[d, 1]
            d2 = positions[m, 2] - receivers[d, 2]
            distance[d, m] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    terms = np.empty((3, n), dtype=np.complex128)  # (d_0 / d_m)^(alpha / 2) exp(-j k (d_m - d_0))
    for d in range(3):
        half_exponent = 0.5 * (params[P_EXP_MS] if d == 0 else params[P_EXP_D])
        reference = max(uvaa_dist[d], MIN_LINK_DISTANCE_M)
        for m in range(n):
            ratio = reference / max(distance[d, m], MIN_LINK_DISTANCE_M)
            terms[d, m] = math.pow(ratio, half_exponent) * unit_phasor(-(k * (distance[d, m] - uvaa_dist[d])))
    for m in range(n):
        psi = k * (distance[0, m] - uvaa_dist[0]) if steer else 0.0
        excitations[m] = currents[m] * unit_phasor(psi)
    for u in range(2):
        total = 0j
        for m in range(n):
            total += terms[1 + u, m] * excitations[m]
        af_users[u] = total
    n_s = rows * cols
    response = np.empty(n_s, dtype=np.complex128)
    to_uav = np.empty(3)
    for s in range(n_s):
        uvaa_ris[s] = 0j
    for m in range(n):  # the STAR-RIS sees UAV m as a plane wave from its own direction
        direction_to(receivers[0], positions[m], to_uav)
        upa(to_uav, rows, cols, params, response)
        weight = terms[0, m] * excitations[m]
        for s in range(n_s):
            uvaa_ris[s] += weight * response[s]
    scale = math.sqrt(params[P_RHO] * math.pow(max(uvaa_dist[0], MIN_LINK_DISTANCE_M), -params[P_EXP_MS]))
    for s in range(n_s):
        uvaa_ris[s] = scale * uvaa_ris[s]


@numba.njit(cache=True)
def normalising_integral(excitations: np.ndarray, relative: np.ndarray, k: float) -> float:
    """Closed form of ``int int |AF|^2 sin th`` (docs/modelling.md sec. 3), the same for both array models:
    ``4 pi sum_mn Re(conj c_m c_n) sinc(k d_mn)`` with numpy's sinc, ``sin(pi x) / (pi x)`` at ``x = k d / pi``."""
    n = relative.shape[0]
    total = 0.0
    for m in range(n):
        total += excitations[m].real ** 2 + excitations[m].imag ** 2
        for q in range(m + 1, n):
            d0 = relative[m, 0] - relative[q, 0]
            d1 = relative[m, 1] - relative[q, 1]
            d2 = relative[m, 2] - relative[q, 2]
            x = k * math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) / np.pi
            y = np.pi * (x if x != 0.0 else 1.0e-20)
            product = excitations[m].real * excitations[q].real + excitations[m].imag * excitations[q].imag
            total += 2.0 * product * (math.sin(y) / y)
    return max(4.0 * np.pi * total, 0.0)
