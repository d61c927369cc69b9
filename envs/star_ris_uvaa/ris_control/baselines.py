"""Non-learning STAR-RIS controllers: the co-phased analytic optimum, random and fixed coefficients."""

from __future__ import annotations

import numpy as np

from ..fast.controllers import COPHASE_MULTIPLIERS, cophase_kernel
from ..physics.constants import TWO_PI
from .base import SUM_RATE, Configure, RisConfiguration, RisProblem, objective_value


def _configuration(
    problem: RisProblem, split: np.ndarray, phase_r: np.ndarray, phase_t: np.ndarray, objective: str
) -> RisConfiguration:
    split = np.clip(split, 0.0, 1.0)
    phase_r, phase_t = np.mod(phase_r, TWO_PI), np.mod(phase_t, TWO_PI)
    config = RisConfiguration(split, phase_r, phase_t, 0.0)
    return RisConfiguration(split, phase_r, phase_t, objective_value(problem, config.coefficients(), objective))


def cophase_configuration(problem: RisProblem, n_multipliers: int = 257) -> RisConfiguration:
    """The sum-rate optimum up to the resolution of a one-dimensional search.

    Each side's elements are co-phased with that side's direct path, so
    ``|h_eff,K| = |h_MK| + sum_s sqrt(a_s) |c_K,s|`` and ``|h_eff,J| = |h_MJ| + sum_s sqrt(1 - a_s) |c_J,s|``.
    Both magnitudes are concave in the splits; the Pareto frontier of the pair is traced exactly by
    ``a_s(mu) = x_s^2 / (x_s^2 + mu^2 y_s^2)`` (``x = |c_K|``, ``y = |c_J|``, the stationary point of
    ``sqrt(a) x + mu sqrt(1 - a) y``), and the sum rate, increasing in both, peaks on it. The search runs
    over ``mu`` on a log grid plus the two pure modes ``a = 1`` and ``a = 0``.

    :param problem: the slot's problem.
    :param n_multipliers: points of the ``mu`` grid (``10^-4 .. 10^4``).
    """
    x, y = np.abs(problem.cascade)
    direct_k, direct_j = np.abs(problem.direct)
    mu = np.logspace(-4.0, 4.0, n_multipliers)[:, None]
    splits = np.concatenate(
        [x**2 / np.maximum(x**2 + (mu * y) ** 2, 1e-300), np.ones((1, x.size)), np.zeros((1, x.size))]
    )
    amplitude_k = direct_k + np.sqrt(splits) @ x
    amplitude_j = direct_j + np.sqrt(1.0 - splits) @ y
    rates = np.log2(1.0 + problem.snr_scale * amplitude_k**2) + np.log2(1.0 + problem.snr_scale * amplitude_j**2)
    best = splits[int(np.argmax(rates))]
    phase_r = np.angle(problem.direct[0]) - np.angle(problem.cascade[0])
    phase_t = np.angle(problem.direct[1]) - np.angle(problem.cascade[1])
    return _configuration(problem, best, phase_r, phase_t, SUM_RATE)


class CophaseController:
    """Analytic co-phasing with the optimised energy split: the upper bound ATSO is judged against."""

    name = "cophase"

    def __init__(self, objective: str = SUM_RATE) -> None:
        self.objective = objective

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Stateless."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        config = cophase_configuration(problem)
        if self.objective == SUM_RATE:
            return config
        value = objective_value(problem, config.coefficients(), self.objective)
        return RisConfiguration(config.reflection_split, config.reflection_phase, config.transmission_phase, value)

    def kernel(self) -> Configure | None:
        """:meth:`configure` compiled (:func:`~star_ris_uvaa.fast.controllers.cophase_kernel`) for the sum-rate
        objective; ``None`` (the reference) for another objective."""
        return _cophase_compiled if self.objective == SUM_RATE else None


def _cophase_compiled(problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
    """:func:`cophase_configuration` on its kernel (draws nothing, like the reference)."""
    split, phase_r, phase_t, objective = cophase_kernel(
        problem.cascade, problem.direct, float(problem.snr_scale), float(problem.bandwidth_hz), COPHASE_MULTIPLIERS
    )
    return RisConfiguration(split, phase_r, phase_t, objective)


class RandomController:
    """Uniform random splits and phases every slot (a lower reference)."""

    name = "random"

    def __init__(self, objective: str = SUM_RATE) -> None:
        self.objective = objective

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Stateless."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        draws = rng.random((3, problem.n_elements))
        return _configuration(problem, draws[0], TWO_PI * draws[1], TWO_PI * draws[2], self.objective)


class FixedController:
    """Constant coefficients: equal split ``a = 0.5`` and zero phases unless given."""

    name = "fixed"

    def __init__(self, objective: str = SUM_RATE, split: float = 0.5) -> None:
        self.objective = objective
        self.split = split

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Stateless."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        n = problem.n_elements
        return _configuration(problem, np.full(n, self.split), np.zeros(n), np.zeros(n), self.objective)
