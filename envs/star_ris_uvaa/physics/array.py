"""UAV virtual antenna array (UVAA): array factor, steering and the normalising integral.

Implements eq. 3 of the paper,

    AF(theta, phi) = sum_m I_m exp(j (Psi_m + k (x_m sin th cos ph + y_m sin th sin ph + z_m cos th))),

with the steering phase ``Psi_m`` of docs/modelling.md sec. 3 (the paper assumes UAVs synchronised in
carrier, time and initial phase; ``Psi_m = 0`` is its literal formula), and the denominator of
eqs. 11-12, ``int_0^2pi int_0^pi |AF|^2 w^2 sin th dth dph``.

Element positions are taken relative to the array's phase centre (any fixed origin gives the same
``|AF|``; the choice only rotates the common phase, which the channel's random fading absorbs).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .geometry import spherical_unit_vectors

ElementPattern = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""Far-field amplitude ``w(theta, phi)`` of one element: arrays of angles (rad) in, same shape out."""


def steering_phases(positions: np.ndarray, direction: np.ndarray, wavenumber: float) -> np.ndarray:
    """Phases ``Psi_m = -k u . p_m`` that make all elements add in phase toward ``direction``.

    :param positions: element positions relative to the phase centre, shape ``(N, 3)`` (m).
    :param direction: unit vector of the steered direction, shape ``(3,)``.
    :param wavenumber: ``k = 2 pi / lambda`` (rad/m).
    :return: shape ``(N,)`` (rad).
    """
    return -wavenumber * (np.asarray(positions, dtype=float) @ np.asarray(direction, dtype=float))


def element_excitations(currents: np.ndarray, phases: np.ndarray) -> np.ndarray:
    """Complex excitations ``c_m = I_m exp(j Psi_m)``.

    :param currents: excitation current weights ``I_m`` in ``[0, 1]`` (constraint 17b), shape ``(N,)``.
    :param phases: steering phases ``Psi_m`` (rad), shape ``(N,)``.
    :return: complex, shape ``(N,)``.
    """
    return np.asarray(currents, dtype=float) * np.exp(1j * np.asarray(phases, dtype=float))


def array_factor(
    excitations: np.ndarray, positions: np.ndarray, directions: np.ndarray, wavenumber: float
) -> np.ndarray:
    """Array factor of eq. 3 toward a batch of directions.

    :param excitations: ``c_m = I_m exp(j Psi_m)``, complex shape ``(N,)``.
    :param positions: element positions relative to the phase centre, shape ``(N, 3)`` (m).
    :param directions: unit vectors ``(sin th cos ph, sin th sin ph, cos th)``, shape ``(D, 3)``.
    :param wavenumber: ``k`` (rad/m).
    :return: complex, shape ``(D,)``.
    """
    phase = wavenumber * (np.asarray(directions, dtype=float) @ np.asarray(positions, dtype=float).T)
    return np.exp(1j * phase) @ excitations


def phase_offsets(terms: np.ndarray) -> np.ndarray:
    """Each element's phase relative to the resultant's: ``arg(t_m conj(sum_n t_n))`` per receiver.

    With unit currents, ``cos`` of the offset says whether an element adds to (near 1) or cancels (near -1) the
    array's field at that receiver, the quantity an excitation rule or a phase-aligning move acts on.

    :param terms: each element's complex contribution toward each receiver, shape ``(R, N)``.
    :return: offsets in ``(-pi, pi]``, shape ``(R, N)`` (rad); 0 for every element of a receiver whose resultant is 0.
    """
    terms = np.asarray(terms, dtype=complex)
    return np.angle(terms * np.conj(terms.sum(axis=-1, keepdims=True)))


def normalising_integral_closed_form(excitations: np.ndarray, positions: np.ndarray, wavenumber: float) -> float:
    """Exact ``int int |AF|^2 sin th dth dph`` for isotropic elements (``w = 1``).

    Uses ``4 pi sum_m sum_n c_m conj(c_n) sinc(k d_mn)`` with ``sinc(x) = sin(x) / x`` (Costa and Abrao,
    arXiv 1810.01487), which follows from integrating ``exp(j k u . (p_m - p_n))`` over the sphere.

    :param excitations: complex shape ``(N,)``.
    :param positions: shape ``(N, 3)`` (m).
    :param wavenumber: ``k`` (rad/m).
    :return: the integral (sr, in units of ``|c|^2``), ``>= 0``.
    """
    positions = np.asarray(positions, dtype=float)
    delta = positions[:, None, :] - positions[None, :, :]
    distance = np.sqrt(np.einsum("ijk,ijk->ij", delta, delta))
    coupling = np.sinc(wavenumber * distance / np.pi)  # numpy's sinc is sin(pi x) / (pi x)
    value = 4.0 * np.pi * np.real(np.conj(excitations) @ coupling @ excitations)
    return float(max(value, 0.0))


def normalising_integral_quadrature(
    excitations: np.ndarray,
    positions: np.ndarray,
    wavenumber: float,
    pattern: ElementPattern | None = None,
    n_theta: int = 181,
    n_phi: int = 360,
) -> float:
    """``int_0^2pi int_0^pi |AF|^2 w^2 sin th dth dph`` by Gauss-Legendre (theta) x trapezoid (phi).

    The general path of eqs. 11-12 for a non-isotropic element pattern ``w``. The phi rule is exact
    for trigonometric polynomials of degree below ``n_phi``; theta uses Gauss-Legendre nodes in
    ``cos theta``, so choose both above ``k * aperture`` for arrays spanning many wavelengths.

    :param excitations: complex shape ``(N,)``.
    :param positions: shape ``(N, 3)`` (m).
    :param wavenumber: ``k`` (rad/m).
    :param pattern: ``w(theta, phi)``; ``None`` means isotropic (``w = 1``).
    :param n_theta: Gauss-Legendre nodes in ``cos theta``.
    :param n_phi: equally spaced azimuth samples.
    :return: the integral (sr, in units of ``|c|^2``).
    """
    if n_theta < 2 or n_phi < 2:
        raise ValueError(f"n_theta and n_phi must be >= 2, got {n_theta} and {n_phi}")
    nodes, weights = np.polynomial.legendre.leggauss(n_theta)
    theta = np.arccos(nodes)  # d(cos th) = sin th d th
    phi = np.arange(n_phi) * (2.0 * np.pi / n_phi)
    total = 0.0
    for row_theta, row_weight in zip(theta, weights):  # one theta ring at a time bounds the memory
        directions = spherical_unit_vectors(row_theta, phi)
        power = np.abs(array_factor(excitations, positions, directions, wavenumber)) ** 2
        if pattern is not None:
            power = power * np.asarray(pattern(np.full_like(phi, row_theta), phi), dtype=float) ** 2
        total += row_weight * power.sum() * (2.0 * np.pi / n_phi)
    return float(total)
