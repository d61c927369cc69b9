"""Exact (near-field) UVAA model: each UAV's own spherical wave to each receiver (``array_model="exact"``).

Eq. 3 is the far-field (Fraunhofer) form: one direction ``u`` and one distance ``d_0`` from the UVAA's
centre serve every UAV, so UAV ``m``'s path differs from the centre's by ``-u . p_m``. The exact model
uses each UAV's own distance ``d_m = |q_m - r|`` to a receiver ``r`` (absolute positions ``q_m``): UAV
``m`` contributes ``c_m sqrt(rho d_m^-alpha) exp(-j k (d_m - d_0))``, i.e. the link's own path-loss law
applied to each UAV's path (free-space amplitude ``1 / d_m`` on the LoS link to the STAR-RIS, ``d_m^-1.8``
at the direct links' ``alpha_d = 3.6``), and the phase of its exact path length. Dividing by the centre's
amplitude ``sqrt(rho d_0^-alpha)`` gives an "array factor toward a point",

    AF_exact(r) = sum_m c_m (d_0 / d_m)^(alpha / 2) exp(-j k (d_m - d_0)),

which tends to eq. 3's ``AF(u)`` as ``r`` recedes (``d_m - d_0 -> -u . p_m``, ``d_0 / d_m -> 1``) and
replaces it in eqs. 4 and 6-7. The STAR-RIS (under a metre across, so its own Fraunhofer distance is a few
metres) sees each UAV as a plane wave from that UAV's own direction: its UPA response (eq. 5) is taken
per UAV. The steering of the default ``steering="ris"`` co-phases each UAV's exact path to the STAR-RIS,
``Psi_m = k (d_m,S - d_0,S)``, the limit of which is eq. 3's ``-k u_S . p_m``.

The normalising integral of eqs. 11-12 is the power the array radiates, which does not depend on where it
is received: the closed form of :func:`.array.normalising_integral_closed_form` is exact for both models
(isotropic point sources), so their gains are normalised alike.
"""

from __future__ import annotations

import numpy as np

from .channels import path_amplitude
from .constants import MIN_LINK_DISTANCE_M
from .geometry import displacement


def path_terms(
    positions: np.ndarray,
    receivers: np.ndarray,
    reference: np.ndarray,
    wavenumber: float,
    exponents: np.ndarray | float,
) -> np.ndarray:
    """Each UAV's path to each receiver relative to the reference point's: ``(d_0 / d_m)^(alpha / 2)
    exp(-j k (d_m - d_0))``, distances floored at :data:`~.constants.MIN_LINK_DISTANCE_M` in the amplitude.

    :param positions: absolute UAV positions ``q_m``, shape ``(N, 3)`` (m).
    :param receivers: receiver points ``r``, shape ``(R, 3)`` (m).
    :param reference: the UVAA's phase centre, shape ``(3,)`` (m); ``d_0 = |reference - r|``.
    :param wavenumber: ``k`` (rad/m).
    :param exponents: path-loss exponent ``alpha`` of each receiver's link, scalar or shape ``(R,)``.
    :return: complex shape ``(R, N)``.
    """
    positions = np.asarray(positions, dtype=float)
    receivers = np.atleast_2d(np.asarray(receivers, dtype=float))
    delta = positions[None, :, :] - receivers[:, None, :]
    distance = np.sqrt(np.einsum("rmi,rmi->rm", delta, delta))
    _, reference_distance = displacement(np.asarray(reference, dtype=float), receivers)
    half_exponent = 0.5 * np.broadcast_to(np.asarray(exponents, dtype=float), reference_distance.shape)
    ratio = np.maximum(reference_distance, MIN_LINK_DISTANCE_M)[:, None] / np.maximum(distance, MIN_LINK_DISTANCE_M)
    path_difference = distance - reference_distance[:, None]
    return np.power(ratio, half_exponent[:, None]) * np.exp(-1j * wavenumber * path_difference)


def exact_steering_phases(
    positions: np.ndarray, target: np.ndarray, reference: np.ndarray, wavenumber: float
) -> np.ndarray:
    """Phases ``Psi_m = k (|q_m - t| - |reference - t|)`` that co-phase every UAV's exact path at ``target``.

    :param positions: absolute UAV positions, shape ``(N, 3)`` (m).
    :param target: the focal point (the STAR-RIS), shape ``(3,)`` (m).
    :param reference: the UVAA's phase centre, shape ``(3,)`` (m).
    :param wavenumber: ``k`` (rad/m).
    :return: shape ``(N,)`` (rad).
    """
    _, distance = displacement(np.asarray(target, dtype=float), np.asarray(positions, dtype=float))
    _, reference_distance = displacement(np.asarray(target, dtype=float), np.asarray(reference, dtype=float)[None])
    return wavenumber * (distance - reference_distance[0])


def exact_array_factor(
    excitations: np.ndarray,
    positions: np.ndarray,
    receivers: np.ndarray,
    reference: np.ndarray,
    wavenumber: float,
    exponents: np.ndarray | float,
) -> np.ndarray:
    """``AF_exact(r) = sum_m c_m (d_0 / d_m)^(alpha / 2) exp(-j k (d_m - d_0))`` toward each receiver point.

    :param excitations: ``c_m = I_m exp(j Psi_m)``, complex shape ``(N,)``.
    :param positions: absolute UAV positions, shape ``(N, 3)`` (m).
    :param receivers: shape ``(R, 3)`` (m).
    :param reference: the UVAA's phase centre, shape ``(3,)`` (m).
    :param wavenumber: ``k`` (rad/m).
    :param exponents: path-loss exponent of each receiver's link, scalar or shape ``(R,)``.
    :return: complex shape ``(R,)``.
    """
    return path_terms(positions, receivers, reference, wavenumber, exponents) @ excitations


def exact_uvaa_ris_channel(
    weighted_paths: np.ndarray, reference_distance: float, reference_gain: float, responses: np.ndarray, exponent: float
) -> np.ndarray:
    """UVAA to STAR-RIS LoS channel of the exact model: ``h_MS = sqrt(rho d_0^-alpha) sum_m w_m a(u_m)``.

    The far-field eq. 4 is the case of one direction for all UAVs, ``a(u_m) = a(u)``, where
    ``sum_m w_m = AF(u_S)``.

    :param weighted_paths: ``w_m = c_m (d_0 / d_m)^(alpha / 2) exp(-j k (d_m - d_0))`` toward the STAR-RIS,
        complex shape ``(N,)``.
    :param reference_distance: ``d_0`` between the UVAA centre and the STAR-RIS (m).
    :param reference_gain: ``rho``.
    :param responses: UPA response ``a(u_m)`` toward each UAV (eq. 5), shape ``(N, N_S)``.
    :param exponent: path-loss exponent (2 = free space).
    :return: complex shape ``(N_S,)``.
    """
    return path_amplitude(reference_gain, reference_distance, exponent) * (weighted_paths @ responses)
