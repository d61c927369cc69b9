"""ATSO: adaptive-temperature simulated annealing of the STAR-RIS coefficients (Algorithm 1).

One sweep per slot over the elements ``s = 0 .. N_S - 1``, warm-started from the previous slot:

1. candidate sets adapt to the temperature ``T``: splits ``clip(a_s + T * da * o)`` and phases
   ``theta_s + T * dtheta * 2k / n`` (``k = -(n-1)/2 .. (n-1)/2``, odd ``n``, so the current value
   is always a candidate; the sets narrow as ``T`` cools);
2. every combination ``(a, theta^R, theta^T)`` is scored by the slot objective with the other elements
   held fixed (the contributions ``S_k, S_j`` are updated incrementally);
3. above ``T_min`` one candidate is drawn from ``p_c ~ exp(m~_c / (kappa T))`` with
   ``m~ = (m - max m) / (max m - min m)`` (metrics normalised to ``[-1, 0]`` so that the temperature is
   free of the objective's units; ``kappa`` = ``selection_scale``), at or below ``T_min`` the best is taken;
4. ``T <- max(alpha T, T_min)`` after each element.

The sweep returns the best configuration it passed through (the warm start included), so its
objective never ends below the starting configuration's. Randomness: one uniform per element, drawn
by the caller from the environment's generator.

``atso_sweep_reference`` here is the numpy reference of the sweep and
:func:`~star_ris_uvaa.fast.controllers.atso_sweep` its compiled kernel (numba); on the same uniforms they
agree to floating-point rounding. :meth:`AtsoController.configure` runs the reference and
:meth:`AtsoController.kernel` returns the same step on the kernel, which the env uses with ``fast_path``.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from ..fast.controllers import atso_sweep
from ..physics.constants import TWO_PI
from .base import PAPER_POWER, SUM_RATE, Configure, RisConfiguration, RisProblem

#: An ATSO sweep: :func:`atso_sweep_reference` or its kernel :func:`~star_ris_uvaa.fast.controllers.atso_sweep`.
Sweep = Callable[..., tuple[float, float]]


def atso_sweep_reference(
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
    """The same sweep in plain numpy (candidates vectorised per element): the reference for tests."""

    def metric(z_k: np.ndarray, z_j: np.ndarray) -> np.ndarray:
        if paper_power:
            return snr * np.abs(z_k + z_j) ** 2
        return bandwidth * (np.log2(1.0 + snr * np.abs(z_k) ** 2) + np.log2(1.0 + snr * np.abs(z_j) ** 2))

    coeff_r = np.sqrt(split) * np.exp(1j * phase_r)
    coeff_t = np.sqrt(1.0 - split) * np.exp(1j * phase_t)
    sum_k = direct_k + np.sum(coeff_r * cascade_k)
    sum_j = direct_j + np.sum(coeff_t * cascade_j)
    start = float(metric(np.asarray(sum_k), np.asarray(sum_j)))
    best, best_step = start, -1
    old = (split.copy(), phase_r.copy(), phase_t.copy())
    temperature = t_init
    for s in range(cascade_k.size):
        base_k = sum_k - np.sqrt(split[s]) * np.exp(1j * phase_r[s]) * cascade_k[s]
        base_j = sum_j - np.sqrt(1.0 - split[s]) * np.exp(1j * phase_t[s]) * cascade_j[s]
        a = np.clip(split[s] + temperature * split_offsets, 0.0, 1.0)
        cand_r = phase_r[s] + temperature * phase_offsets
        cand_t = phase_t[s] + temperature * phase_offsets
        z_k = base_k + np.sqrt(a)[:, None, None] * np.exp(1j * cand_r)[None, :, None] * cascade_k[s]
        z_j = base_j + np.sqrt(1.0 - a)[:, None, None] * np.exp(1j * cand_t)[None, None, :] * cascade_j[s]
        metrics = metric(*np.broadcast_arrays(z_k, z_j)).ravel()
        choice = int(np.argmax(metrics))
        top, bottom = metrics[choice], metrics.min()
        if temperature > t_min and top > bottom:
            cumulative = np.cumsum(np.exp((metrics - top) / (selection_scale * temperature * (top - bottom))))
            choice = int(np.searchsorted(cumulative, uniforms[s] * cumulative[-1]))
        ia, ir, it = np.unravel_index(choice, (a.size, cand_r.size, cand_t.size))
        split[s] = a[ia]
        phase_r[s] = cand_r[ir] % TWO_PI
        phase_t[s] = cand_t[it] % TWO_PI
        sum_k = base_k + np.sqrt(a[ia]) * np.exp(1j * cand_r[ir]) * cascade_k[s]
        sum_j = base_j + np.sqrt(1.0 - a[ia]) * np.exp(1j * cand_t[it]) * cascade_j[s]
        if metrics[choice] > best:
            best, best_step = float(metrics[choice]), s
        temperature = max(cooling * temperature, t_min)
    for array, saved in zip((split, phase_r, phase_t), old):
        array[best_step + 1 :] = saved[best_step + 1 :]
    return best, start


class AtsoController:
    """The ATSO STAR-RIS agent (Algorithm 1), warm-started from its previous slot.

    :param t_init: initial temperature ``T_init``.
    :param cooling: cooling rate ``alpha`` in ``(0, 1]``.
    :param t_min: minimum temperature ``T_min``.
    :param amplitude_candidates: odd number of split candidates per element.
    :param phase_candidates: odd number of phase candidates per element and side.
    :param amplitude_spread: split step at ``T = 1`` (candidates span ``a +- T * spread``).
    :param phase_spread: phase reach at ``T = 1`` (rad): candidates ``theta + T spread 2k / n`` for
        ``k = -(n-1)/2 .. (n-1)/2``, the whole circle in ``n`` equal steps when ``spread = pi``.
    :param selection_scale: ``kappa``: at temperature ``T`` a candidate whose normalised metric is
        ``kappa T`` below the best is ``e`` times less likely to be drawn.
    :param objective: ``"sum_rate"`` (default) or ``"paper_power"`` (the paper's ``|S_k + S_j|^2``).

    :meth:`configure` runs the numpy sweep (:func:`atso_sweep_reference`); :meth:`kernel` returns the same
    step on the compiled sweep, which the env runs with ``fast_path=True``. Both share the warm start.
    """

    name = "atso"

    def __init__(
        self,
        t_init: float = 1.0,
        cooling: float = 0.95,
        t_min: float = 0.1,
        amplitude_candidates: int = 3,
        phase_candidates: int = 5,
        amplitude_spread: float = 0.5,
        phase_spread: float = np.pi,
        selection_scale: float = 0.05,
        objective: str = SUM_RATE,
    ) -> None:
        if objective not in (SUM_RATE, PAPER_POWER):
            raise ValueError(f"objective must be '{SUM_RATE}' or '{PAPER_POWER}', got {objective!r}")
        for label, count in (("amplitude_candidates", amplitude_candidates), ("phase_candidates", phase_candidates)):
            if count < 1 or count % 2 == 0:
                raise ValueError(f"{label} must be a positive odd integer, got {count}")
        if not selection_scale > 0.0:
            raise ValueError(f"selection_scale must be > 0, got {selection_scale}")
        self.t_init, self.cooling, self.t_min = float(t_init), float(cooling), float(t_min)
        self.selection_scale = float(selection_scale)
        self.split_offsets = amplitude_spread * np.linspace(-1.0, 1.0, amplitude_candidates)
        # Offsets 2k/n for k = -(n-1)/2 .. (n-1)/2: at T = 1 and spread pi they are n distinct, equally
        # spaced points of the circle (linspace(-1, 1) would put -pi and +pi, one phase, in twice).
        half = phase_candidates // 2
        self.phase_offsets = phase_spread * 2.0 * np.arange(-half, half + 1) / phase_candidates
        if amplitude_candidates == 1:
            self.split_offsets = np.zeros(1)
        self.objective = objective
        self._state: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._direct_phase: np.ndarray | None = None

    @property
    def candidates_per_element(self) -> int:
        """``N_C``: candidates scored per element."""
        return self.split_offsets.size * self.phase_offsets.size**2

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Start from an equal split with uniform random phases."""
        phases = rng.random((2, n_elements)) * TWO_PI
        self._state = (np.full(n_elements, 0.5), phases[0], phases[1])
        self._direct_phase = None

    def sweep_arguments(
        self, problem: RisProblem, split: np.ndarray, phase_r: np.ndarray, phase_t: np.ndarray, uniforms: np.ndarray
    ) -> tuple[Any, ...]:
        """
        The arguments of a sweep (either) for one slot (it updates ``split``, ``phase_r``, ``phase_t`` in place).

        :param uniforms: One uniform draw in [0, 1) per element, shape ``(N_S,)`` (the acceptance tests).
        """
        return (
            problem.cascade[0],
            problem.cascade[1],
            complex(problem.direct[0]),
            complex(problem.direct[1]),
            float(problem.snr_scale),
            float(problem.bandwidth_hz),
            split,
            phase_r,
            phase_t,
            uniforms,
            self.t_init,
            self.cooling,
            self.t_min,
            self.selection_scale,
            self.split_offsets,
            self.phase_offsets,
            self.objective == PAPER_POWER,
        )

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        """One slot's sweep on the numpy reference, warm-started from the previous slot."""
        return self._configure(atso_sweep_reference, problem, rng)

    def kernel(self) -> Configure:
        """:meth:`configure` on the compiled sweep (same draws, same result to rounding)."""
        return partial(self._configure, atso_sweep)

    def _configure(self, sweep: Sweep, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        if self._state is None or self._state[0].size != problem.n_elements:
            self.reset(problem.n_elements, rng)
        assert self._state is not None
        split, phase_r, phase_t = (array.copy() for array in self._state)
        # Warm start in the direct paths' phase frame: the Rayleigh direct links are redrawn every slot,
        # and only the RIS phases relative to them matter (eqs. 11-12), so rotate by their change.
        direct_phase = np.angle(problem.direct)
        if self._direct_phase is not None:
            rotation = direct_phase - self._direct_phase
            phase_r = np.mod(phase_r + rotation[0], TWO_PI)
            phase_t = np.mod(phase_t + rotation[1], TWO_PI)
        self._direct_phase = direct_phase
        best, _ = sweep(*self.sweep_arguments(problem, split, phase_r, phase_t, rng.random(problem.n_elements)))
        self._state = (split, phase_r, phase_t)
        return RisConfiguration(split.copy(), phase_r.copy(), phase_t.copy(), float(best))
