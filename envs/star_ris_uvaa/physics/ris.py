"""STAR-RIS model: UPA element layout, far-field response, energy-splitting coefficients.

- Eqs. 1-2: ``Theta^R = diag(sqrt(a^R_s) e^{j theta^R_s})`` and ``Theta^T = diag(sqrt(a^T_s) e^{j theta^T_s})``
  with ``a^R_s + a^T_s = 1`` (energy splitting, lossless elements, constraints 17i-17k).
- Eqs. 5, 9: the UPA response is the Kronecker product of a row factor and a column factor; for a
  far-field direction ``u`` (from the RIS toward the other end of the link) element ``(r, q)`` at
  offset ``d = r d_r e_row + q d_c e_col`` from the first element has phase ``-k d . u``
  (docs/modelling.md sec. 4). Element ``s = r * cols + q`` (row-major, as ``np.kron(row, col)``).
"""

from __future__ import annotations

import numpy as np


def upa_element_offsets(
    rows: int, cols: int, row_spacing: float, col_spacing: float, row_axis: np.ndarray, col_axis: np.ndarray
) -> np.ndarray:
    """Element offsets of a ``rows x cols`` UPA from its first element.

    :param rows: ``N_S^R`` elements along ``row_axis``.
    :param cols: ``N_S^C`` elements along ``col_axis``.
    :param row_spacing: ``d_r`` (m).
    :param col_spacing: ``d_c`` (m).
    :param row_axis: unit vector ``e_row``, shape ``(3,)``.
    :param col_axis: unit vector ``e_col``, shape ``(3,)``.
    :return: shape ``(rows * cols, 3)`` (m), row-major element order.
    """
    r = np.arange(rows, dtype=float)[:, None, None] * row_spacing * np.asarray(row_axis, dtype=float)
    q = np.arange(cols, dtype=float)[None, :, None] * col_spacing * np.asarray(col_axis, dtype=float)
    return (r + q).reshape(rows * cols, 3)


def upa_response(
    directions: np.ndarray,
    rows: int,
    cols: int,
    row_spacing: float,
    col_spacing: float,
    row_axis: np.ndarray,
    col_axis: np.ndarray,
    wavenumber: float,
) -> np.ndarray:
    """Far-field UPA steering vectors (eqs. 5 and 9) for a batch of directions.

    Computed as the Kronecker product of a row factor ``exp(-j k r d_r (u . e_row))`` and a column
    factor ``exp(-j k q d_c (u . e_col))``: ``O(rows + cols)`` exponentials per direction.

    :param directions: unit vectors from the RIS toward the far end, shape ``(D, 3)``.
    :param rows: ``N_S^R``.
    :param cols: ``N_S^C``.
    :param row_spacing: ``d_r`` (m).
    :param col_spacing: ``d_c`` (m).
    :param row_axis: ``e_row``, shape ``(3,)``.
    :param col_axis: ``e_col``, shape ``(3,)``.
    :param wavenumber: ``k`` (rad/m).
    :return: unit-modulus complex array, shape ``(D, rows * cols)``.
    """
    directions = np.atleast_2d(np.asarray(directions, dtype=float))
    cos_row = directions @ np.asarray(row_axis, dtype=float)  # (D,)
    cos_col = directions @ np.asarray(col_axis, dtype=float)
    row_factor = np.exp(-1j * wavenumber * row_spacing * np.outer(cos_row, np.arange(rows)))  # (D, rows)
    col_factor = np.exp(-1j * wavenumber * col_spacing * np.outer(cos_col, np.arange(cols)))  # (D, cols)
    return (row_factor[:, :, None] * col_factor[:, None, :]).reshape(directions.shape[0], rows * cols)


def star_ris_coefficients(
    reflection_split: np.ndarray, reflection_phase: np.ndarray, transmission_phase: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonals of ``Theta^R`` and ``Theta^T`` (eqs. 1-2) under energy splitting.

    :param reflection_split: ``a^R_s`` in ``[0, 1]``, shape ``(N_S,)``; ``a^T_s = 1 - a^R_s``.
    :param reflection_phase: ``theta^R_s`` (rad), shape ``(N_S,)``.
    :param transmission_phase: ``theta^T_s`` (rad), shape ``(N_S,)``.
    :return: ``(theta_r, theta_t)``, complex shape ``(N_S,)`` each; ``|theta_r|^2 + |theta_t|^2 = 1``.
    :raises ValueError: if any split lies outside ``[0, 1]`` or is not finite.
    """
    split = np.asarray(reflection_split, dtype=float)
    if not np.all(np.isfinite(split)) or np.any(split < 0.0) or np.any(split > 1.0):
        raise ValueError("reflection_split (a^R) must lie in [0, 1] for every element")
    theta_r = np.sqrt(split) * np.exp(1j * np.asarray(reflection_phase, dtype=float))
    theta_t = np.sqrt(1.0 - split) * np.exp(1j * np.asarray(transmission_phase, dtype=float))
    return theta_r, theta_t
