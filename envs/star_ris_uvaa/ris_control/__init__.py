"""STAR-RIS controllers (the STAR-RIS agent of the heterogeneous MDP) behind one small interface.

``ScenarioConfig.ris_controller`` names one of :data:`CONTROLLER_NAMES`: the built-ins below or a
controller added with :func:`register_controller` (see :mod:`.registry`). A controller's ``configure`` is
its numpy reference; ``atso`` and ``cophase`` also declare a compiled twin with ``kernel()`` (in
:mod:`star_ris_uvaa.fast.controllers`), which the env runs with ``fast_path=True`` (:func:`slot_configure`).
"""

from __future__ import annotations

from typing import Any

from ..fast.controllers import atso_sweep
from .atso import AtsoController, atso_sweep_reference
from .base import (
    PAPER_POWER,
    SUM_RATE,
    Configure,
    RisConfiguration,
    RisController,
    RisProblem,
    objective_value,
    slot_configure,
)
from .baselines import CophaseController, FixedController, RandomController, cophase_configuration
from .registry import (
    CONTROLLER_NAMES,
    ControllerFactory,
    _register_built_in,
    controller_factory,
    register_controller,
    unregister_controller,
)

__all__ = [
    "CONTROLLER_NAMES",
    "PAPER_POWER",
    "SUM_RATE",
    "AtsoController",
    "Configure",
    "ControllerFactory",
    "CophaseController",
    "FixedController",
    "RandomController",
    "RisConfiguration",
    "RisController",
    "RisProblem",
    "atso_sweep",
    "atso_sweep_reference",
    "controller_factory",
    "cophase_configuration",
    "make_controller",
    "objective_value",
    "register_controller",
    "slot_configure",
    "unregister_controller",
]


def _atso(config: Any) -> RisController:
    return AtsoController(
        t_init=config.atso_t_init,
        cooling=config.atso_cooling,
        t_min=config.atso_t_min,
        amplitude_candidates=config.atso_amplitude_candidates,
        phase_candidates=config.atso_phase_candidates,
        amplitude_spread=config.atso_amplitude_spread,
        phase_spread=config.atso_phase_spread_rad,
        selection_scale=config.atso_selection_scale,
        objective=config.atso_objective,
    )


_register_built_in("atso", _atso)
_register_built_in("cophase", lambda config: CophaseController(objective=config.atso_objective))
_register_built_in("random", lambda config: RandomController(objective=config.atso_objective))
_register_built_in("fixed", lambda config: FixedController(objective=config.atso_objective))


def make_controller(config: Any) -> RisController:
    """The controller named by ``config.ris_controller``, built by its registered factory (the built-ins
    with the config's ATSO settings and objective)."""
    return controller_factory(config.ris_controller)(config)
