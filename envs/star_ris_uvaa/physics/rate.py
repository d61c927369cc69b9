"""Received signal, beamforming gains and sum rate (eqs. 11-13).

Side index 0 is the same-side (reflected, K) user and 1 the opposite-side (transmitted, J) user.
"""

from __future__ import annotations

import numpy as np


def cascade_coefficients(uvaa_ris: np.ndarray, ris_users: np.ndarray) -> np.ndarray:
    """Per-element cascade ``c_{U,s} = h_MS,s h_SU,s`` so that ``h_MS^T Theta h_SU = sum_s Theta_s c_{U,s}``.

    :param uvaa_ris: ``h_MS``, complex shape ``(N_S,)``.
    :param ris_users: ``h_SU`` per user, complex shape ``(U, N_S)``.
    :return: complex shape ``(U, N_S)``.
    """
    return uvaa_ris[None, :] * ris_users


def received_amplitudes(cascade: np.ndarray, ris_coefficients: np.ndarray, direct: np.ndarray) -> np.ndarray:
    """Effective channels ``h_MS^T Theta h_SU + h_MU`` of the numerators of eqs. 11-12.

    :param cascade: ``c_{U,s}``, complex shape ``(U, N_S)``.
    :param ris_coefficients: diagonal of ``Theta`` seen by each user (``Theta^R`` for K, ``Theta^T``
        for J), complex shape ``(U, N_S)``.
    :param direct: direct channels ``h_MU``, complex shape ``(U,)``.
    :return: complex shape ``(U,)``.
    """
    return np.einsum("us,us->u", cascade, ris_coefficients) + direct


def beamforming_gains(received: np.ndarray, normalising_integral: float, array_efficiency: float = 1.0) -> np.ndarray:
    """Gains ``G_U = 4 pi |h_eff|^2 eta / int int |AF|^2 w^2 sin th`` (eqs. 11-12).

    :param received: effective channels, complex shape ``(U,)``.
    :param normalising_integral: the denominator (from :mod:`.array`), ``>= 0``.
    :param array_efficiency: ``eta`` in ``[0, 1]``.
    :return: linear gains shape ``(U,)``; zero when the array radiates nothing (all ``I_m = 0``).
    """
    if normalising_integral <= 0.0:
        return np.zeros(np.shape(received))
    return 4.0 * np.pi * array_efficiency * np.abs(received) ** 2 / normalising_integral


def user_rates(gains: np.ndarray, transmit_power: float, noise_power: float, bandwidth: float) -> np.ndarray:
    """Per-user Shannon rates ``B log2(1 + P_t G_U / sigma^2)`` (the two terms of eq. 13).

    :param gains: linear gains, shape ``(U,)``.
    :param transmit_power: ``P_t`` (W).
    :param noise_power: ``sigma^2`` (W).
    :param bandwidth: ``B`` (Hz).
    :return: rates shape ``(U,)`` (bit/s).
    """
    return bandwidth * np.log2(1.0 + transmit_power * np.asarray(gains) / noise_power)


def sum_rate(gains: np.ndarray, transmit_power: float, noise_power: float, bandwidth: float) -> float:
    """System rate ``R = sum_U B log2(1 + P_t G_U / sigma^2)`` (eq. 13), bit/s."""
    return float(np.sum(user_rates(gains, transmit_power, noise_power, bandwidth)))
