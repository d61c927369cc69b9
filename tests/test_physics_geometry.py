"""Geometry helpers and physical constants / dB conversions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from star_ris_uvaa.physics import constants, geometry


def test_displacement_unit_vectors_and_distances(rng: np.random.Generator) -> None:
    origin = rng.uniform(-10, 10, 3)
    targets = rng.uniform(-10, 10, (7, 3))
    targets[3] = origin
    unit, distance = geometry.displacement(origin, targets)
    for i, target in enumerate(targets):
        assert distance[i] == pytest.approx(math.dist(origin, target), abs=1e-12)
    keep = np.arange(7) != 3
    np.testing.assert_allclose(np.linalg.norm(unit[keep], axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(origin + unit[keep] * distance[keep, None], targets[keep], rtol=1e-12)
    np.testing.assert_array_equal(unit[3], 0.0)
    assert distance[3] == 0.0


def test_pairwise_distances_and_close_pairs(rng: np.random.Generator) -> None:
    points = rng.uniform(0, 3, (6, 3))
    points[5] = points[0] + np.array([0.3, 0.0, 0.0])
    d = geometry.pairwise_distances(points)
    for i in range(6):
        for j in range(6):
            assert d[i, j] == pytest.approx(math.dist(points[i], points[j]), abs=1e-12)
    close = geometry.close_pairs(points, 0.5)
    np.testing.assert_array_equal(close, (d < 0.5) & ~np.eye(6, dtype=bool))
    assert close[0, 5] and close[5, 0] and not close.diagonal().any()
    # Exactly D_min apart is not a collision (constraint 17f is D >= D_min).
    pair = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    assert not geometry.close_pairs(pair, 0.5).any()


def test_outside_box() -> None:
    low, high = np.array([0.0, 0.0, 60.0]), np.array([1.0, 1.0, 90.0])
    points = np.array([[0.5, 0.5, 70.0], [0.0, 1.0, 90.0], [1.0001, 0.5, 70.0], [0.5, 0.5, 59.9]])
    np.testing.assert_array_equal(geometry.outside_box(points, low, high), [False, False, True, True])


def test_cosine_similarity() -> None:
    a = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    b = np.array([[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(geometry.cosine_similarity(a, b), [1.0, math.sqrt(0.5), 0.0, -1.0], rtol=1e-12)


def test_spherical_unit_vectors_convention_of_eq3() -> None:
    theta = np.array([0.0, np.pi / 2, np.pi / 2, np.pi])
    phi = np.array([1.0, 0.0, np.pi / 2, 0.0])
    u = geometry.spherical_unit_vectors(theta, phi)
    np.testing.assert_allclose(u, [[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 0, -1]], atol=1e-15)
    grid = geometry.spherical_unit_vectors(np.linspace(0, np.pi, 5)[:, None], np.linspace(-np.pi, np.pi, 7)[None])
    assert grid.shape == (5, 7, 3)
    np.testing.assert_allclose(np.linalg.norm(grid, axis=-1), 1.0, rtol=1e-12)


def test_constants_and_decibel_conversions() -> None:
    assert constants.wavelength_m(2.4e9) == pytest.approx(0.124913524, rel=1e-8)
    assert constants.db_to_linear(30.0) == pytest.approx(1000.0)
    assert constants.linear_to_db(0.01) == pytest.approx(-20.0)
    assert constants.dbm_to_watt(30.0) == pytest.approx(1.0)
    assert constants.watt_to_dbm(1e-3) == pytest.approx(0.0, abs=1e-12)
    value = 1.234e-9
    assert constants.dbm_to_watt(constants.watt_to_dbm(value)) == pytest.approx(value, rel=1e-12)
    # -155 dBm/Hz over 2 MHz = -92.0 dBm = 6.31e-13 W.
    sigma2 = constants.noise_power_w(-155.0, 2e6)
    assert sigma2 == pytest.approx(10 ** ((-155.0 + 10 * math.log10(2e6) - 30) / 10), rel=1e-12)
    assert constants.watt_to_dbm(sigma2) == pytest.approx(-91.99, abs=0.01)
    wavelength = constants.wavelength_m(2.4e9)
    assert constants.free_space_reference_gain(wavelength) == pytest.approx((wavelength / (4 * math.pi)) ** 2)


def test_the_separation_hold_refuses_the_moves_that_would_collide_in_a_chain() -> None:
    """UAVs at x = 0, 5, 10 m (D_min = 1 m): A stays, B moves to 0.6 m (next to A, held), C to 5.3 m (next to
    B once B is held: held on the second pass), D moves freely; nothing is closer than 1 m afterwards."""
    previous = np.array([[0.0, 0, 60], [5.0, 0, 60], [10.0, 0, 60], [30.0, 0, 60]])
    proposed = np.array([[0.0, 0, 60], [0.6, 0, 60], [5.3, 0, 60], [35.0, 0, 60]])
    positions, held = geometry.hold_separation(previous, proposed, 1.0)
    np.testing.assert_array_equal(held, [False, True, True, False])
    np.testing.assert_array_equal(positions, [previous[0], previous[1], previous[2], proposed[3]])
    assert not geometry.close_pairs(positions, 1.0).any()
    np.testing.assert_array_equal(proposed[1], [0.6, 0, 60])  # the input is not modified


def test_the_separation_hold_leaves_an_earlier_close_pair_that_does_not_move(rng: np.random.Generator) -> None:
    previous = np.array([[0.0, 0, 60], [0.2, 0, 60], [9.0, 0, 60]])
    proposed = previous + np.array([[0.0, 0, 0], [0.0, 0, 0], [-8.5, 0, 0]])  # the third flies into the pair
    positions, held = geometry.hold_separation(previous, proposed, 1.0)
    np.testing.assert_array_equal(held, [False, False, True])
    np.testing.assert_array_equal(positions, previous)
    # random swarms: afterwards every close pair is one of two UAVs that were close already and did not move
    for _ in range(50):
        previous = rng.uniform(0, 20, (8, 3))
        proposed = previous + rng.uniform(-5, 5, (8, 3)) * (rng.random((8, 1)) < 0.8)
        positions, held = geometry.hold_separation(previous, proposed, 3.0)
        moved = np.any(positions != previous, axis=1)
        close = geometry.close_pairs(positions, 3.0)
        assert not close[moved].any()
        assert np.all(close <= geometry.close_pairs(previous, 3.0))
        np.testing.assert_array_equal(positions[~held], proposed[~held])
