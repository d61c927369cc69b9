"""STAR-RIS: UPA layout and steering vectors (eqs. 5, 9) and energy-splitting coefficients (eqs. 1-2)."""

from __future__ import annotations

import numpy as np
import pytest

from star_ris_uvaa.physics import ris
from star_ris_uvaa.scenario import RIS_COL_AXIS, RIS_NORMAL, RIS_ROW_AXIS

WAVELENGTH = 299_792_458.0 / 2.4e9
K = 2.0 * np.pi / WAVELENGTH


def random_unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_upa_element_offsets_from_explicit_positions(rng: np.random.Generator) -> None:
    rows, cols, d_r, d_c = 4, 5, 0.06, 0.07
    offsets = ris.upa_element_offsets(rows, cols, d_r, d_c, RIS_ROW_AXIS, RIS_COL_AXIS)
    centre = np.array([1500.0, 1500.0, 20.0])
    expected = [
        centre + r * d_r * RIS_ROW_AXIS + q * d_c * RIS_COL_AXIS - centre for r in range(rows) for q in range(cols)
    ]
    np.testing.assert_allclose(offsets, expected, atol=1e-15)
    # The RIS lies in the x-z plane: every element offset is orthogonal to the surface normal (+y).
    np.testing.assert_allclose(offsets @ RIS_NORMAL, 0.0, atol=1e-15)
    assert np.cross(RIS_ROW_AXIS, RIS_COL_AXIS) @ RIS_NORMAL != 0


def test_upa_response_unit_modulus_and_far_field_phase(rng: np.random.Generator) -> None:
    rows, cols = 6, 10
    spacing = WAVELENGTH / 2
    directions = random_unit_vectors(rng, 25)
    response = ris.upa_response(directions, rows, cols, spacing, spacing, RIS_ROW_AXIS, RIS_COL_AXIS, K)
    assert response.shape == (25, rows * cols)
    np.testing.assert_allclose(np.abs(response), 1.0, rtol=1e-12)
    # Far-field phase -k (p_s - p_0) . u from explicit element positions, element s = r * cols + q.
    p0 = np.array([1500.0, 1500.0, 20.0])
    positions = np.array(
        [p0 + r * spacing * RIS_ROW_AXIS + q * spacing * RIS_COL_AXIS for r in range(rows) for q in range(cols)]
    )
    expected = np.exp(-1j * K * directions @ (positions - p0).T)
    np.testing.assert_allclose(response, expected, rtol=1e-9, atol=1e-9)
    assert np.all(response[:, 0] == 1.0)  # the first element is the phase reference


def test_upa_response_phase_progression_and_kronecker_structure(rng: np.random.Generator) -> None:
    rows, cols, d_r, d_c = 3, 4, 0.05, 0.08
    for u in random_unit_vectors(rng, 10):
        response = ris.upa_response(u, rows, cols, d_r, d_c, RIS_ROW_AXIS, RIS_COL_AXIS, K)[0].reshape(rows, cols)
        # Constant phase step along a row (column index) and along a column (row index), as in eq. 5.
        step_col = np.exp(-1j * K * d_c * (u @ RIS_COL_AXIS))
        step_row = np.exp(-1j * K * d_r * (u @ RIS_ROW_AXIS))
        np.testing.assert_allclose(response[:, 1:] / response[:, :-1], step_col, rtol=1e-10)
        np.testing.assert_allclose(response[1:, :] / response[:-1, :], step_row, rtol=1e-10)
        row_vec = step_row ** np.arange(rows)
        col_vec = step_col ** np.arange(cols)
        np.testing.assert_allclose(response.reshape(-1), np.kron(row_vec, col_vec), rtol=1e-10)


def test_upa_response_is_flat_broadside_and_depends_only_on_in_plane_cosines() -> None:
    broadside = np.array([RIS_NORMAL, -RIS_NORMAL])
    response = ris.upa_response(broadside, 6, 10, 0.06, 0.06, RIS_ROW_AXIS, RIS_COL_AXIS, K)
    np.testing.assert_allclose(response, 1.0, atol=1e-15)
    # A direction and its mirror image through the RIS plane (reflection vs transmission side) see the
    # same steering vector: only u . e_row and u . e_col enter.
    u = np.array([0.3, -0.5, 0.2])
    u /= np.linalg.norm(u)
    mirror = u * np.array([1.0, -1.0, 1.0])
    a, b = ris.upa_response(np.array([u, mirror]), 6, 10, 0.06, 0.06, RIS_ROW_AXIS, RIS_COL_AXIS, K)
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_star_ris_coefficients_energy_splitting(rng: np.random.Generator) -> None:
    split = rng.uniform(0, 1, 60)
    split[:2] = [0.0, 1.0]
    phase_r, phase_t = rng.uniform(0, 2 * np.pi, (2, 60))
    theta_r, theta_t = ris.star_ris_coefficients(split, phase_r, phase_t)
    # a^R + a^T = 1 for every element (lossless energy splitting, constraint 17k).
    np.testing.assert_allclose(np.abs(theta_r) ** 2 + np.abs(theta_t) ** 2, 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.abs(theta_r) ** 2, split, atol=1e-15)
    np.testing.assert_allclose(np.angle(theta_r[2:] * np.exp(-1j * phase_r[2:])), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.angle(theta_t[:1] * np.exp(-1j * phase_t[:1])), 0.0, atol=1e-12)


@pytest.mark.parametrize("bad", [-0.01, 1.01, np.nan, np.inf])
def test_star_ris_coefficients_reject_bad_splits(bad: float) -> None:
    split = np.array([0.5, bad])
    with pytest.raises(ValueError, match=r"reflection_split \(a\^R\) must lie in \[0, 1\]"):
        ris.star_ris_coefficients(split, np.zeros(2), np.zeros(2))
