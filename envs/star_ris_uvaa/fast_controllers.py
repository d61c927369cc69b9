"""Compiled equivalents of STAR-RIS controllers, used by the fast path (:mod:`.fast_slot`).

Only stateless controllers whose numpy implementation dominates the slot are mirrored here; the
numpy controllers of :mod:`.ris_control` remain the reference (``fast_path=False`` runs them, and
``tests/test_fast_path.py`` compares whole episodes of both). :func:`fast_configure` picks the
compiled version for an exact :class:`~.ris_control.CophaseController` and otherwise calls the
controller's own ``configure``, so wrapped or subclassed controllers keep their behaviour.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .ris_control import CophaseController, RisConfiguration, RisController, RisProblem
from .ris_control.base import SUM_RATE

TWO_PI = 2.0 * np.pi
COPHASE_MULTIPLIERS = np.logspace(-4.0, 4.0, 257)
"""The ``mu`` grid of :func:`~.ris_control.cophase_configuration` (its default ``n_multipliers``)."""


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


def fast_configure(controller: RisController, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
    """``controller.configure(problem, rng)``, compiled where an equivalent exists.

    :param controller: the simulator's STAR-RIS agent.
    :param problem: the slot's problem.
    :param rng: the env's generator (the compiled co-phasing draws nothing, like the reference).
    """
    if type(controller) is CophaseController and controller.objective == SUM_RATE:
        split, phase_r, phase_t, objective = cophase_kernel(
            problem.cascade,
            problem.direct,
            float(problem.snr_scale),
            float(problem.bandwidth_hz),
            COPHASE_MULTIPLIERS,
        )
        return RisConfiguration(split, phase_r, phase_t, objective)
    return controller.configure(problem, rng)
