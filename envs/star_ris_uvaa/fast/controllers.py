"""Compiled kernels of the STAR-RIS controllers (numba): ATSO's sweep and the co-phased optimum.

Each kernel mirrors a numpy reference in :mod:`star_ris_uvaa.ris_control` and is declared by its
controller's ``kernel()`` (see :func:`~star_ris_uvaa.ris_control.base.slot_configure`):

- :func:`atso_sweep` mirrors :func:`~star_ris_uvaa.ris_control.atso.atso_sweep_reference`
  (:class:`~star_ris_uvaa.ris_control.AtsoController`);
- :func:`cophase_kernel` mirrors :func:`~star_ris_uvaa.ris_control.cophase_configuration`
  (:class:`~star_ris_uvaa.ris_control.CophaseController`).

The kernels take plain arrays and floats and import nothing from :mod:`star_ris_uvaa.ris_control`, so
that the controllers can import them. On the same inputs (and the same uniforms) a kernel and its
reference agree to floating-point rounding (``tests/test_ris_control.py``, ``tests/test_fast_path.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..physics.constants import TWO_PI

COPHASE_MULTIPLIERS = np.logspace(-4.0, 4.0, 257)
"""The ``mu`` grid of :func:`~star_ris_uvaa.ris_control.cophase_configuration` (its default ``n_multipliers``)."""


@numba.njit(cache=True, fastmath=False)
def _metric(z_k: complex, z_j: complex, snr: float, bandwidth: float, paper_power: bool) -> float:
    if paper_power:
        total = z_k + z_j
        return snr * (total.real * total.real + total.imag * total.imag)
    p_k = z_k.real * z_k.real + z_k.imag * z_k.imag
    p_j = z_j.real * z_j.real + z_j.imag * z_j.imag
    return bandwidth * (np.log2(1.0 + snr * p_k) + np.log2(1.0 + snr * p_j))


@numba.njit(cache=True, fastmath=False)
def _unit(angle: float) -> complex:
    """``exp(j angle)`` as ``cos + j sin`` (what numba's complex ``exp`` returns for a zero real part)."""
    return complex(np.cos(angle), np.sin(angle))


@numba.njit(cache=True, fastmath=False)
def _draw(weights: np.ndarray, uniform: float) -> int:
    """Index drawn with probability proportional to ``weights``: the first ``c`` whose running sum
    reaches ``uniform * total``, accumulated in candidate order as ``np.cumsum`` in the reference."""
    total = 0.0
    for c in range(weights.shape[0]):
        total += weights[c]
    target, running = uniform * total, 0.0
    for c in range(weights.shape[0]):
        running += weights[c]
        if running >= target:
            return c
    return weights.shape[0] - 1


@numba.njit(cache=True, fastmath=False)
def _tempered_draw(metrics: np.ndarray, weights: np.ndarray, top: float, scale: float, uniform: float) -> int:
    """Candidate drawn with weight ``exp((metric - top) / scale)`` (each weight computed once, into ``weights``)."""
    for c in range(metrics.shape[0]):
        weights[c] = np.exp((metrics[c] - top) / scale)
    return _draw(weights, uniform)


@numba.njit(cache=True, fastmath=False)
def _contributions(
    cascade_k: np.ndarray,
    cascade_j: np.ndarray,
    direct_k: complex,
    direct_j: complex,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, complex, complex]:
    """Each element's contribution at K and at J (complex shape ``(N_S,)`` each; ``exp(j x)`` as ``cos x +
    j sin x``) and the received sums, the direct links first, in element order."""
    n = cascade_k.shape[0]
    contrib_k = np.empty(n, dtype=np.complex128)
    contrib_j = np.empty(n, dtype=np.complex128)
    sum_k, sum_j = direct_k, direct_j
    for s in range(n):
        contrib_k[s] = np.sqrt(split[s]) * _unit(phase_r[s]) * cascade_k[s]
        contrib_j[s] = np.sqrt(1.0 - split[s]) * _unit(phase_t[s]) * cascade_j[s]
        sum_k += contrib_k[s]
        sum_j += contrib_j[s]
    return contrib_k, contrib_j, sum_k, sum_j


@numba.njit(cache=True, fastmath=False)
def _candidate_metrics(
    base_k: complex,
    base_j: complex,
    rot_r: np.ndarray,
    rot_t: np.ndarray,
    split: float,
    temperature: float,
    split_offsets: np.ndarray,
    snr: float,
    bandwidth: float,
    paper_power: bool,
    metrics: np.ndarray,
    log_k: np.ndarray,
    log_j: np.ndarray,
) -> tuple[float, float, int]:
    """The metric of each candidate ``(a, theta^R, theta^T)`` of one element into ``metrics`` (shape
    ``(n_a n_p^2,)``, split-major), with ``log_k``, ``log_j`` (shape ``(n_a, n_p)``) as scratch.

    :param base_k: the received sum at K without this element (complex); ``base_j`` likewise for J.
    :param rot_r: ``exp(j theta^R_p) c_{K,s}`` of each phase candidate, complex shape ``(n_p,)``; ``rot_t``
        likewise with ``theta^T_p`` and ``c_{J,s}``.
    :param split: the element's ``a^R_s``; its candidates are ``clip(a + T offset, 0, 1)``.
    :param temperature: the sweep's ``T`` at this element.
    :return: ``(largest metric, smallest metric, index of the first largest)``.
    """
    n_a, n_p = split_offsets.shape[0], rot_r.shape[0]
    index, top, bottom, choice = 0, -np.inf, np.inf, 0
    for ia in range(n_a):
        a = min(max(split + temperature * split_offsets[ia], 0.0), 1.0)
        amp_r, amp_t = np.sqrt(a), np.sqrt(1.0 - a)
        if not paper_power:
            for p in range(n_p):  # the n_p K-terms and n_p J-terms of this split candidate
                z_k = base_k + amp_r * rot_r[p]
                z_j = base_j + amp_t * rot_t[p]
                log_k[ia, p] = np.log2(1.0 + snr * (z_k.real * z_k.real + z_k.imag * z_k.imag))
                log_j[ia, p] = np.log2(1.0 + snr * (z_j.real * z_j.real + z_j.imag * z_j.imag))
        for ir in range(n_p):
            z_k = base_k + amp_r * rot_r[ir]
            for it in range(n_p):
                if paper_power:
                    value = _metric(z_k, base_j + amp_t * rot_t[it], snr, bandwidth, True)
                else:
                    value = bandwidth * (log_k[ia, ir] + log_j[ia, it])
                metrics[index] = value
                if value > top:
                    top, choice = value, index
                bottom = min(bottom, value)
                index += 1
    return top, bottom, choice


@numba.njit(cache=True, fastmath=False)
def atso_sweep(
    cascade_k: np.ndarray,
    cascade_j: np.ndarray,
    direct_k: complex,
    direct_j: complex,
    snr: float,
    bandwidth: float,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
    uniforms: np.ndarray,
    t_init: float,
    cooling: float,
    t_min: float,
    selection_scale: float,
    split_offsets: np.ndarray,
    phase_offsets: np.ndarray,
    paper_power: bool,
) -> tuple[float, float]:
    """One ATSO sweep, updating ``split``, ``phase_r``, ``phase_t`` (shape ``(N_S,)``) in place.

    For the ``sum_rate`` objective the metric of a candidate ``(a, theta^R, theta^T)`` is separable,
    ``B (f_K(a, theta^R) + f_J(a, theta^T))`` with ``f_U = log2(1 + snr |z_U|^2)`` (eq. 13), so each
    element costs ``2 n_a n_p`` logarithms instead of ``2 n_a n_p^2``; every candidate's metric is still
    formed as ``B (f_K + f_J)``, bit for bit the value the full loop gives, and each candidate's
    tempered weight is computed once. ``paper_power`` (``snr |z_K + z_J|^2``) is not separable and runs
    the full candidate loop.

    :param cascade_k: ``c_{K,s}``, complex shape ``(N_S,)``; ``cascade_j`` likewise for J.
    :param direct_k: ``h_MK`` (complex); ``direct_j`` likewise.
    :param snr: ``snr_scale`` of the slot (1 / channel power units).
    :param bandwidth: ``B`` (Hz).
    :param split: ``a^R_s``, shape ``(N_S,)``; ``phase_r``, ``phase_t``: phases (rad), shape ``(N_S,)``.
    :param uniforms: one uniform in ``[0, 1)`` per element, shape ``(N_S,)``.
    :param split_offsets: shape ``(n_a,)``; ``phase_offsets``: shape ``(n_p,)`` (rad at ``T = 1``).
    :return: ``(best objective, starting objective)``.
    """
    n = cascade_k.shape[0]
    n_a, n_p = split_offsets.shape[0], phase_offsets.shape[0]
    contrib_k, contrib_j, sum_k, sum_j = _contributions(
        cascade_k, cascade_j, direct_k, direct_j, split, phase_r, phase_t
    )
    start = _metric(sum_k, sum_j, snr, bandwidth, paper_power)
    best, best_step = start, -1
    old_split, old_r, old_t = split.copy(), phase_r.copy(), phase_t.copy()
    metrics = np.empty(n_a * n_p * n_p)
    weights = np.empty(n_a * n_p * n_p)
    rot_r = np.empty(n_p, dtype=np.complex128)
    rot_t = np.empty(n_p, dtype=np.complex128)
    log_k = np.empty((n_a, n_p))
    log_j = np.empty((n_a, n_p))
    temperature = t_init
    for s in range(n):
        base_k = sum_k - contrib_k[s]
        base_j = sum_j - contrib_j[s]
        for p in range(n_p):
            rot_r[p] = _unit(phase_r[s] + temperature * phase_offsets[p]) * cascade_k[s]
            rot_t[p] = _unit(phase_t[s] + temperature * phase_offsets[p]) * cascade_j[s]
        top, bottom, choice = _candidate_metrics(
            base_k, base_j, rot_r, rot_t, split[s], temperature, split_offsets, snr, bandwidth, paper_power,
            metrics, log_k, log_j,
        )  # fmt: skip
        if temperature > t_min and top > bottom:  # step 3: tempered draw; else the (first) best
            choice = _tempered_draw(metrics, weights, top, selection_scale * temperature * (top - bottom), uniforms[s])
        ia, rest = choice // (n_p * n_p), choice % (n_p * n_p)
        ir, it = rest // n_p, rest % n_p
        a = min(max(split[s] + temperature * split_offsets[ia], 0.0), 1.0)
        sum_k = base_k + np.sqrt(a) * rot_r[ir]
        sum_j = base_j + np.sqrt(1.0 - a) * rot_t[it]
        split[s] = a
        phase_r[s] = (phase_r[s] + temperature * phase_offsets[ir]) % TWO_PI
        phase_t[s] = (phase_t[s] + temperature * phase_offsets[it]) % TWO_PI
        if metrics[choice] > best:
            best, best_step = metrics[choice], s
        temperature = max(cooling * temperature, t_min)
    for s in range(best_step + 1, n):
        split[s], phase_r[s], phase_t[s] = old_split[s], old_r[s], old_t[s]
    return best, start


@numba.njit(cache=True)
def cophase_kernel(
    cascade: np.ndarray, direct: np.ndarray, snr_scale: float, bandwidth: float, multipliers: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """:func:`~.ris_control.cophase_configuration` compiled: the co-phased sum-rate optimum.

    Each side's elements are co-phased with its direct path, and the split is searched on the
    Pareto frontier ``a_s(mu) = x_s^2 / (x_s^2 + mu^2 y_s^2)`` (``x = |c_K|``, ``y = |c_J|``) over the
    ``mu`` grid plus the pure modes ``a = 1`` and ``a = 0``, maximising eq. 13's rate.

    :param cascade: ``c_{U,s}``, complex shape ``(2, N_S)``.
    :param direct: ``(h_MK, h_MJ)``, complex shape ``(2,)``.
    :param snr_scale: a user's SNR per unit ``|h_eff|^2``.
    :param bandwidth: ``B`` (Hz).
    :param multipliers: the ``mu`` grid, shape ``(M,)``.
    :return: ``(a^R, theta^R, theta^T)`` each shape ``(N_S,)``, and the sum rate (bit/s).
    """
    n = cascade.shape[1]
    x, y = np.empty(n), np.empty(n)
    for s in range(n):
        x[s], y[s] = abs(cascade[0, s]), abs(cascade[1, s])
    direct_k, direct_j = abs(direct[0]), abs(direct[1])
    best_rate, best_row = -np.inf, 0
    for row in range(multipliers.shape[0] + 2):
        amplitude_k, amplitude_j = 0.0, 0.0
        for s in range(n):
            if row < multipliers.shape[0]:
                mu_y = multipliers[row] * y[s]
                split = x[s] ** 2 / max(x[s] ** 2 + mu_y**2, 1e-300)
            else:
                split = 1.0 if row == multipliers.shape[0] else 0.0
            amplitude_k += math.sqrt(split) * x[s]
            amplitude_j += math.sqrt(1.0 - split) * y[s]
        amplitude_k += direct_k
        amplitude_j += direct_j
        rate = math.log2(1.0 + snr_scale * amplitude_k**2) + math.log2(1.0 + snr_scale * amplitude_j**2)
        if rate > best_rate:  # first maximum, as np.argmax
            best_rate, best_row = rate, row
    split_out, phase_r, phase_t = np.empty(n), np.empty(n), np.empty(n)
    angle_k = math.atan2(direct[0].imag, direct[0].real)
    angle_j = math.atan2(direct[1].imag, direct[1].real)
    received_k, received_j = 0j, 0j
    for s in range(n):
        if best_row < multipliers.shape[0]:
            mu_y = multipliers[best_row] * y[s]
            split = x[s] ** 2 / max(x[s] ** 2 + mu_y**2, 1e-300)
        else:
            split = 1.0 if best_row == multipliers.shape[0] else 0.0
        split = min(max(split, 0.0), 1.0)
        split_out[s] = split
        phase_r[s] = (angle_k - math.atan2(cascade[0, s].imag, cascade[0, s].real)) % TWO_PI
        phase_t[s] = (angle_j - math.atan2(cascade[1, s].imag, cascade[1, s].real)) % TWO_PI
        # Coefficients of eqs. 1-2 and the received signals of eqs. 11-12, for the objective.
        received_k += cascade[0, s] * (math.sqrt(split) * complex(math.cos(phase_r[s]), math.sin(phase_r[s])))
        received_j += cascade[1, s] * (math.sqrt(1.0 - split) * complex(math.cos(phase_t[s]), math.sin(phase_t[s])))
    received_k += direct[0]
    received_j += direct[1]
    objective = bandwidth * (
        math.log2(1.0 + snr_scale * abs(received_k) ** 2) + math.log2(1.0 + snr_scale * abs(received_j) ** 2)
    )
    return split_out, phase_r, phase_t, objective
