"""UVAA array factor (eq. 3), steering phases and the normalising integral of eqs. 11-12."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from star_ris_uvaa.physics import array
from star_ris_uvaa.physics.geometry import spherical_unit_vectors

WAVELENGTH = 299_792_458.0 / 2.4e9
K = 2.0 * np.pi / WAVELENGTH


def paper_array_factor(currents, phases, positions, theta, phi) -> complex:  # type: ignore[no-untyped-def]
    """Eq. 3 with the steering phase, written as an explicit per-element sum over (theta, phi)."""
    total = 0j
    for current, psi, (x, y, z) in zip(currents, phases, positions):
        arg = psi + K * (
            x * math.sin(theta) * math.cos(phi) + y * math.sin(theta) * math.sin(phi) + z * math.cos(theta)
        )
        total += current * complex(math.cos(arg), math.sin(arg))
    return total


def angles_of(direction: np.ndarray) -> tuple[float, float]:
    """(theta, phi) of a unit vector in eq. 3's convention."""
    return math.acos(float(direction[2])), math.atan2(float(direction[1]), float(direction[0]))


def random_geometry(rng: np.random.Generator, n: int, extent_wavelengths: float) -> tuple[np.ndarray, np.ndarray]:
    """Random element positions in a cube of the given size and random complex excitations."""
    positions = rng.uniform(-0.5, 0.5, (n, 3)) * extent_wavelengths * WAVELENGTH
    excitations = rng.uniform(0.1, 1.0, n) * np.exp(1j * rng.uniform(0, 2 * np.pi, n))
    return positions, excitations


def test_array_factor_matches_explicit_per_element_sum_of_eq3(rng: np.random.Generator) -> None:
    for _ in range(10):
        n = int(rng.integers(1, 9))
        positions = rng.uniform(-50.0, 50.0, (n, 3))
        currents, phases = rng.uniform(0, 1, n), rng.uniform(-np.pi, np.pi, n)
        theta, phi = rng.uniform(0, np.pi, 6), rng.uniform(-np.pi, np.pi, 6)
        directions = spherical_unit_vectors(theta, phi)
        af = array.array_factor(array.element_excitations(currents, phases), positions, directions, K)
        expected = [paper_array_factor(currents, phases, positions, t, p) for t, p in zip(theta, phi)]
        np.testing.assert_allclose(af, expected, rtol=1e-9, atol=1e-9)


def test_steered_array_factor_equals_sum_of_currents(rng: np.random.Generator) -> None:
    for _ in range(20):
        n = int(rng.integers(1, 17))
        positions = rng.uniform(-50.0, 50.0, (n, 3))
        currents = rng.uniform(0, 1, n)
        target = rng.normal(size=3)
        target /= np.linalg.norm(target)
        phases = array.steering_phases(positions, target, K)
        # Psi_m = -k u . p_m written out with the target's angles.
        theta0, phi0 = angles_of(target)
        expected_phases = [
            -K * (x * math.sin(theta0) * math.cos(phi0) + y * math.sin(theta0) * math.sin(phi0) + z * math.cos(theta0))
            for x, y, z in positions
        ]
        np.testing.assert_allclose(phases, expected_phases, rtol=1e-12, atol=1e-9)
        af = array.array_factor(array.element_excitations(currents, phases), positions, target[None, :], K)[0]
        assert af == pytest.approx(currents.sum(), rel=1e-9, abs=1e-9)
        # ... which is the maximum of |AF| over all directions (triangle inequality).
        others = spherical_unit_vectors(rng.uniform(0, np.pi, 200), rng.uniform(-np.pi, np.pi, 200))
        assert np.all(
            np.abs(array.array_factor(array.element_excitations(currents, phases), positions, others, K))
            <= currents.sum() * (1 + 1e-12)
        )


def test_array_factor_magnitude_is_independent_of_the_phase_centre(rng: np.random.Generator) -> None:
    positions = rng.uniform(-20, 20, (6, 3))
    excitations = rng.uniform(0, 1, 6) * np.exp(1j * rng.uniform(0, 2 * np.pi, 6))
    directions = spherical_unit_vectors(rng.uniform(0, np.pi, 50), rng.uniform(-np.pi, np.pi, 50))
    shifted = positions + rng.uniform(-100, 100, 3)
    np.testing.assert_allclose(
        np.abs(array.array_factor(excitations, positions, directions, K)),
        np.abs(array.array_factor(excitations, shifted, directions, K)),
        rtol=1e-8,
    )


def test_sinc_identity_used_by_the_closed_form() -> None:
    x = np.linspace(1e-6, 60.0, 1001)
    np.testing.assert_allclose(np.sinc(x / np.pi), np.sin(x) / x, rtol=1e-12, atol=1e-15)
    assert np.sinc(0.0) == 1.0


def test_closed_form_single_and_two_element_analytic_values(rng: np.random.Generator) -> None:
    # One element: 4 pi |c|^2.
    c = 0.7 * np.exp(0.3j)
    assert array.normalising_integral_closed_form(np.array([c]), np.zeros((1, 3)), K) == pytest.approx(
        4 * np.pi * 0.49, rel=1e-12
    )
    # Two elements at distance d: 4 pi (|c1|^2 + |c2|^2 + 2 Re(c1 conj(c2)) sin(kd) / (kd)).
    for _ in range(10):
        c1, c2 = rng.uniform(0, 1, 2) * np.exp(1j * rng.uniform(0, 2 * np.pi, 2))
        d = rng.uniform(0.01, 3.0) * WAVELENGTH
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        positions = np.array([np.zeros(3), d * axis]) + rng.uniform(-5, 5, 3)
        expected = 4 * np.pi * (abs(c1) ** 2 + abs(c2) ** 2 + 2 * (c1 * np.conj(c2)).real * math.sin(K * d) / (K * d))
        value = array.normalising_integral_closed_form(np.array([c1, c2]), positions, K)
        assert value == pytest.approx(expected, rel=1e-10)


def test_closed_form_against_module_quadrature_random_geometries(rng: np.random.Generator) -> None:
    """Random 2-8 element arrays spanning up to 3 wavelengths: relative error < 1e-4 (here far below)."""
    for _ in range(25):
        n = int(rng.integers(2, 9))
        positions, excitations = random_geometry(rng, n, rng.uniform(0.2, 3.0))
        closed = array.normalising_integral_closed_form(excitations, positions, K)
        quadrature = array.normalising_integral_quadrature(excitations, positions, K, n_theta=96, n_phi=96)
        assert quadrature == pytest.approx(closed, rel=1e-4)


def test_closed_form_against_scipy_dblquad(rng: np.random.Generator) -> None:
    """Adaptive quadrature of |AF|^2 sin(theta) over the sphere, the AF from eq. 3 itself."""
    for _ in range(3):
        n = int(rng.integers(2, 9))
        positions, excitations = random_geometry(rng, n, 1.5)

        def integrand(
            theta: float, phi: float, positions: np.ndarray = positions, excitations: np.ndarray = excitations
        ) -> float:
            u = np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])
            af = np.sum(excitations * np.exp(1j * K * positions @ u))
            return float(abs(af) ** 2 * math.sin(theta))

        value, _ = integrate.dblquad(integrand, 0.0, 2 * np.pi, 0.0, np.pi, epsabs=0.0, epsrel=1e-7)
        assert array.normalising_integral_closed_form(excitations, positions, K) == pytest.approx(value, rel=1e-4)


def test_closed_form_of_widely_spaced_elements_tends_to_incoherent_sum(rng: np.random.Generator) -> None:
    """UAV-scale spacing (metres, hundreds of wavelengths): |I - 4 pi sum |c|^2| <= 4 pi sum |c_m c_n| / (k d_mn)."""
    positions = rng.uniform(-50, 50, (8, 3))
    excitations = rng.uniform(0, 1, 8) * np.exp(1j * rng.uniform(0, 2 * np.pi, 8))
    value = array.normalising_integral_closed_form(excitations, positions, K)
    incoherent = 4 * np.pi * np.sum(np.abs(excitations) ** 2)
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    off = ~np.eye(8, dtype=bool)
    bound = 4 * np.pi * np.sum(np.outer(np.abs(excitations), np.abs(excitations))[off] / (K * distance[off]))
    assert abs(value - incoherent) <= bound
    assert bound < 1e-2 * incoherent


def test_quadrature_with_isotropic_pattern_equals_closed_form(rng: np.random.Generator) -> None:
    positions, excitations = random_geometry(rng, 5, 2.0)
    unit = array.normalising_integral_quadrature(
        excitations, positions, K, pattern=lambda t, p: np.ones_like(t), n_theta=96, n_phi=96
    )
    assert unit == pytest.approx(array.normalising_integral_closed_form(excitations, positions, K), rel=1e-9)


@pytest.mark.parametrize(
    ("pattern", "expected"),
    [
        (lambda t, p: np.abs(np.cos(t)), 4 * np.pi / 3),  # 2 pi * int cos^2 sin = 2 pi * 2/3
        (lambda t, p: np.sin(t), 8 * np.pi / 3),  # 2 pi * int sin^3 = 2 pi * 4/3
        (lambda t, p: np.sin(t) * np.abs(np.cos(p)), 4 * np.pi / 3),  # pi * 4/3
    ],
    ids=["abs-cos-theta", "sin-theta", "sin-theta-abs-cos-phi"],
)
def test_quadrature_with_non_isotropic_pattern_single_element(pattern, expected: float) -> None:  # type: ignore[no-untyped-def]
    value = array.normalising_integral_quadrature(
        np.array([1.0 + 0j]), np.zeros((1, 3)), K, pattern=pattern, n_theta=64, n_phi=64
    )
    assert value == pytest.approx(expected, rel=1e-10)


def test_quadrature_with_non_isotropic_pattern_against_dblquad(rng: np.random.Generator) -> None:
    positions, excitations = random_geometry(rng, 3, 1.0)

    def w(theta, phi):  # type: ignore[no-untyped-def]
        return np.abs(np.cos(theta)) * (1.0 + 0.5 * np.cos(phi))

    def integrand(theta: float, phi: float) -> float:
        u = np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])
        af = np.sum(excitations * np.exp(1j * K * positions @ u))
        return float(abs(af) ** 2 * w(theta, phi) ** 2 * math.sin(theta))

    reference, _ = integrate.dblquad(integrand, 0.0, 2 * np.pi, 0.0, np.pi, epsabs=0.0, epsrel=1e-8)
    value = array.normalising_integral_quadrature(excitations, positions, K, pattern=w, n_theta=128, n_phi=128)
    assert value == pytest.approx(reference, rel=1e-4)


def test_quadrature_rejects_too_few_nodes() -> None:
    with pytest.raises(ValueError, match="n_theta and n_phi must be >= 2"):
        array.normalising_integral_quadrature(np.ones(1, complex), np.zeros((1, 3)), K, n_theta=1)


def test_zero_currents_radiate_nothing() -> None:
    positions = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    excitations = array.element_excitations(np.zeros(2), np.array([0.3, 1.0]))
    assert array.normalising_integral_closed_form(excitations, positions, K) == 0.0
    assert np.all(array.array_factor(excitations, positions, np.eye(3), K) == 0)


def test_steered_directivity_grows_with_the_swarm_and_unsteered_does_not(rng: np.random.Generator) -> None:
    """D = 4 pi |AF(u)|^2 / int |AF|^2 toward the RIS direction u, UAVs spread over tens of metres (>> lambda).

    Steered, equal currents: D = N^2 / (N + sum_{m != n} sinc(k d_mn)) -> N (the sinc terms are ~1/(k d)).
    Unsteered (Psi = 0, the paper's literal eq. 3): |AF|^2 is a sum of N random phasors, so E[D] -> 1 for
    every N. Averages over 2000 geometries; the unsteered mean has SE ~ 1 / sqrt(2000) (|AF|^2 / N is close
    to exponential), checked within 5 SE.
    """
    u = np.array([0.0, 0.8, -0.6])
    for n in (4, 16):
        steered: list[float] = []
        unsteered: list[float] = []
        for _ in range(2000):
            positions = rng.uniform(-20, 20, (n, 3))
            for phases, out in ((array.steering_phases(positions, u, K), steered), (np.zeros(n), unsteered)):
                c = array.element_excitations(np.ones(n), phases)
                af = array.array_factor(c, positions, u[None], K)[0]
                out.append(4 * np.pi * abs(af) ** 2 / array.normalising_integral_closed_form(c, positions, K))
        assert np.mean(steered) == pytest.approx(n, rel=0.01)
        assert abs(np.mean(unsteered) - 1.0) < 5 / np.sqrt(2000)
