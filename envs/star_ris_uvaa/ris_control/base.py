"""The STAR-RIS agent's interface: a per-slot problem, a configuration, and its objective.

A controller sees one slot's channels (``RisProblem``) and returns the coefficients of eqs. 1-2
(``RisConfiguration``). Side 0 is the reflected (K) user, side 1 the transmitted (J) user.

A controller's ``configure`` is its numpy reference. A controller may also declare a compiled twin: a
method ``kernel()`` returning a callable with ``configure``'s signature (same draws from ``rng``, same
result to rounding) or ``None``. :func:`slot_configure` is where the env picks one of the two, once per
env: the kernel with ``fast_path=True`` where there is one, ``configure`` otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

SUM_RATE = "sum_rate"
PAPER_POWER = "paper_power"


@dataclass(frozen=True)
class RisProblem:
    """One slot's STAR-RIS optimisation problem.

    :param cascade: per-element cascade ``c_{U,s} = h_MS,s h_SU,s``, complex shape ``(2, N_S)``.
    :param direct: direct channels ``(h_MK, h_MJ)``, complex shape ``(2,)``.
    :param snr_scale: ``P_t 4 pi eta / (sigma^2 int |AF|^2)``: a user's SNR is ``snr_scale |h_eff|^2``.
    :param bandwidth_hz: ``B`` (Hz).
    """

    cascade: np.ndarray
    direct: np.ndarray
    snr_scale: float
    bandwidth_hz: float

    @property
    def n_elements(self) -> int:
        return int(self.cascade.shape[1])


@dataclass(frozen=True)
class RisConfiguration:
    """STAR-RIS coefficients of one slot (eqs. 1-2) and the controller's objective value.

    :param reflection_split: ``a^R_s`` in ``[0, 1]``, shape ``(N_S,)``; ``a^T_s = 1 - a^R_s``.
    :param reflection_phase: ``theta^R_s`` in ``[0, 2 pi)``, shape ``(N_S,)``.
    :param transmission_phase: ``theta^T_s`` in ``[0, 2 pi)``, shape ``(N_S,)``.
    :param objective: the controller's objective at this configuration.
    """

    reflection_split: np.ndarray
    reflection_phase: np.ndarray
    transmission_phase: np.ndarray
    objective: float

    def coefficients(self) -> np.ndarray:
        """Diagonals of ``Theta^R`` and ``Theta^T`` stacked, complex shape ``(2, N_S)``."""
        return np.stack(
            [
                np.sqrt(self.reflection_split) * np.exp(1j * self.reflection_phase),
                np.sqrt(1.0 - self.reflection_split) * np.exp(1j * self.transmission_phase),
            ]
        )


def effective_channels(problem: RisProblem, coefficients: np.ndarray) -> np.ndarray:
    """``h_MS^T Theta h_SU + h_MU`` for both users, complex shape ``(2,)``."""
    return np.einsum("us,us->u", problem.cascade, coefficients) + problem.direct


def objective_value(problem: RisProblem, coefficients: np.ndarray, objective: str = SUM_RATE) -> float:
    """The per-slot objective: the sum rate (bit/s) or the paper's ``|S_k + S_j|^2`` (in SNR units)."""
    received = effective_channels(problem, coefficients)
    if objective == SUM_RATE:
        return float(problem.bandwidth_hz * np.sum(np.log2(1.0 + problem.snr_scale * np.abs(received) ** 2)))
    if objective == PAPER_POWER:
        return float(problem.snr_scale * np.abs(received.sum()) ** 2)
    raise ValueError(f"objective must be '{SUM_RATE}' or '{PAPER_POWER}', got {objective!r}")


class RisController(Protocol):
    """What the environment needs from a STAR-RIS agent."""

    name: str

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Forget any state (warm starts) at the start of an episode."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        """Choose this slot's coefficients; draw randomness only from ``rng``."""
        ...


#: ``configure``'s signature: ``(problem, rng) -> RisConfiguration``.
Configure = Callable[[RisProblem, np.random.Generator], RisConfiguration]


def _defining_class(cls: type, attribute: str) -> type | None:
    """The first class of ``cls``'s MRO whose own namespace holds ``attribute``."""
    return next((klass for klass in cls.__mro__ if attribute in vars(klass)), None)


def slot_configure(controller: RisController, fast_path: bool) -> Configure:
    """What a slot calls to configure the STAR-RIS: ``controller.kernel()`` or ``controller.configure``.

    The kernel is used when ``fast_path`` is set, the controller declares ``kernel()`` and it returns a
    callable, and the kernel belongs to the controller's ``configure``: declared by the class that defines
    ``configure`` or by a subclass of it. A subclass (or an instance) that overrides ``configure`` without
    declaring its own ``kernel`` therefore runs its own ``configure``, and a controller without ``kernel``
    (any user's) runs on the reference path.

    :param controller: the STAR-RIS agent.
    :param fast_path: ``ScenarioConfig.fast_path``.
    """
    if not fast_path or "configure" in vars(controller):
        return controller.configure
    kernel_owner = _defining_class(type(controller), "kernel")
    configure_owner = _defining_class(type(controller), "configure")
    if kernel_owner is None or configure_owner is None or not issubclass(kernel_owner, configure_owner):
        return controller.configure
    kernel: Configure | None = controller.kernel()  # type: ignore[attr-defined]
    return controller.configure if kernel is None else kernel
