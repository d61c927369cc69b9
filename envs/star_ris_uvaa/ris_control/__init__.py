"""STAR-RIS controllers (the STAR-RIS agent of the heterogeneous MDP) behind one small interface."""

from __future__ import annotations

from typing import Any

from .atso import AtsoController, atso_sweep, atso_sweep_reference
from .base import PAPER_POWER, SUM_RATE, RisConfiguration, RisController, RisProblem, objective_value
from .baselines import CophaseController, FixedController, RandomController, cophase_configuration

__all__ = [
    "PAPER_POWER",
    "SUM_RATE",
    "AtsoController",
    "CophaseController",
    "FixedController",
    "RandomController",
    "RisConfiguration",
    "RisController",
    "RisProblem",
    "atso_sweep",
    "atso_sweep_reference",
    "cophase_configuration",
    "make_controller",
    "objective_value",
]


def make_controller(config: Any) -> RisController:
    """The controller named by ``config.ris_controller`` with the config's ATSO settings."""
    objective = config.atso_objective
    if config.ris_controller == "atso":
        return AtsoController(
            t_init=config.atso_t_init,
            cooling=config.atso_cooling,
            t_min=config.atso_t_min,
            amplitude_candidates=config.atso_amplitude_candidates,
            phase_candidates=config.atso_phase_candidates,
            amplitude_spread=config.atso_amplitude_spread,
            phase_spread=config.atso_phase_spread_rad,
            selection_scale=config.atso_selection_scale,
            objective=objective,
        )
    factories: dict[str, type[CophaseController] | type[RandomController] | type[FixedController]] = {
        "cophase": CophaseController,
        "random": RandomController,
        "fixed": FixedController,
    }
    if config.ris_controller not in factories:
        raise ValueError(f"ris_controller must be one of {['atso', *factories]}, got {config.ris_controller!r}")
    return factories[config.ris_controller](objective=objective)
