"""Link models of the three channel types (eqs. 4, 6-8, 10).

Generation (``sample_*``, drawing from an explicit ``rng``) is separate from application (the
deterministic channel functions take the drawn fading as an argument), so that a slot can be
replayed exactly and the fast and reference paths can be compared on the same draws.

Channels are complex baseband amplitudes in sqrt(W/W) (linear, unit transmit amplitude).
"""

from __future__ import annotations

import numpy as np

from .constants import MIN_LINK_DISTANCE_M


def sample_complex_gaussian(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Circularly symmetric ``CN(0, 1)`` samples: ``E|h|^2 = 1``.

    :param rng: the generator to draw from.
    :param shape: output shape.
    :return: complex array of ``shape``.
    """
    draws = rng.standard_normal((*shape, 2))
    return (draws[..., 0] + 1j * draws[..., 1]) * np.sqrt(0.5)


def path_amplitude(reference_gain: float, distance: np.ndarray | float, exponent: float) -> np.ndarray | float:
    """Large-scale amplitude ``sqrt(rho d^-alpha)``, with ``d`` floored at :data:`MIN_LINK_DISTANCE_M`.

    :param reference_gain: ``rho`` at 1 m (linear).
    :param distance: link distance(s) ``d`` (m), ``>= 0`` (below 1 m the 1 m gain applies).
    :param exponent: path-loss exponent ``alpha``.
    :return: amplitude(s) (linear), same shape as ``distance``.
    """
    return np.sqrt(reference_gain * np.power(np.maximum(distance, MIN_LINK_DISTANCE_M), -exponent))


def uvaa_ris_channel(
    af_toward_ris: complex,
    distance: float,
    reference_gain: float,
    ris_response: np.ndarray,
    exponent: float = 2.0,
) -> np.ndarray:
    """UVAA to STAR-RIS LoS channel ``h_MS = AF(u_S) sqrt(rho d_MS^-2) a(u)`` (eq. 4).

    :param af_toward_ris: array factor toward the RIS (complex scalar).
    :param distance: ``d_MS`` between the UVAA centre and the RIS (m).
    :param reference_gain: ``rho``.
    :param ris_response: UPA response ``h^LoS_MS`` toward the UVAA (eq. 5), shape ``(N_S,)``.
    :param exponent: path-loss exponent (2 = free space, the paper's eq. 4).
    :return: complex shape ``(N_S,)``.
    """
    return af_toward_ris * path_amplitude(reference_gain, distance, exponent) * ris_response


def uvaa_user_channel(
    af_toward_users: np.ndarray,
    distances: np.ndarray,
    reference_gain: float,
    exponent: float,
    fading: np.ndarray,
    extra_loss_db: float = 0.0,
) -> np.ndarray:
    """Blocked UVAA to user Rayleigh channels ``h_MU = AF(u_U) sqrt(rho d^-alpha_d) h~`` (eqs. 6-7).

    :param af_toward_users: array factor toward each user, complex shape ``(U,)``.
    :param distances: UVAA-centre to user distances, shape ``(U,)`` (m).
    :param reference_gain: ``rho``.
    :param exponent: ``alpha_d``.
    :param fading: ``h~ ~ CN(0, 1)``, complex shape ``(U,)``.
    :param extra_loss_db: additional blockage loss on the direct link (dB, ``>= 0``; 0 is the paper).
    :return: complex shape ``(U,)``.
    """
    blockage = 10.0 ** (-extra_loss_db / 20.0)
    return af_toward_users * path_amplitude(reference_gain, distances, exponent) * fading * blockage


def ris_user_channel(
    distances: np.ndarray,
    reference_gain: float,
    exponent: float,
    rician_factor: float,
    los_response: np.ndarray,
    nlos: np.ndarray,
) -> np.ndarray:
    """STAR-RIS to user Rician channels (eqs. 8 and 10).

    ``h_SU = sqrt(rho d^-alpha_r) (sqrt(beta / (1 + beta)) h^LoS + sqrt(1 / (1 + beta)) h^NLoS)``.

    :param distances: RIS to user distances, shape ``(U,)`` (m).
    :param reference_gain: ``rho``.
    :param exponent: ``alpha_r``.
    :param rician_factor: ``beta`` (linear, ``>= 0``).
    :param los_response: UPA responses toward the users (eq. 9), shape ``(U, N_S)``.
    :param nlos: ``CN(0, I)`` scattered components, shape ``(U, N_S)``.
    :return: complex shape ``(U, N_S)``; ``E|h_SU,s|^2 = rho d^-alpha_r``.
    """
    los_weight = np.sqrt(rician_factor / (1.0 + rician_factor))
    nlos_weight = np.sqrt(1.0 / (1.0 + rician_factor))
    amplitude = np.asarray(path_amplitude(reference_gain, distances, exponent))
    return amplitude[:, None] * (los_weight * los_response + nlos_weight * nlos)
