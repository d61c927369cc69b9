"""User STAR-RIS controllers: ``register_controller`` makes a name valid for ``ris_controller``."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa.config import ScenarioConfig
from star_ris_uvaa.ris_control import (
    CONTROLLER_NAMES,
    FixedController,
    RisConfiguration,
    RisProblem,
    make_controller,
    register_controller,
    unregister_controller,
)

TINY: dict[str, Any] = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 5}


class AllReflect:
    """Every element reflects everything (``a^R = 1``) with zero phases; counts its calls."""

    name = "all_reflect"

    def __init__(self) -> None:
        self.calls = 0

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        self.calls = 0

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        self.calls += 1
        n = problem.n_elements
        return RisConfiguration(np.ones(n), np.zeros(n), np.zeros(n), 0.0)


@pytest.fixture
def all_reflect() -> Iterator[str]:
    register_controller("all_reflect", lambda config: AllReflect())
    yield "all_reflect"
    unregister_controller("all_reflect")


def test_built_ins_are_registered_in_order() -> None:
    assert tuple(CONTROLLER_NAMES) == ("atso", "cophase", "random", "fixed")
    assert "atso" in CONTROLLER_NAMES and "nope" not in CONTROLLER_NAMES and len(CONTROLLER_NAMES) == 4


def test_a_registered_controller_runs_inside_the_env(all_reflect: str) -> None:
    assert all_reflect in CONTROLLER_NAMES
    env = gymnasium.make(star_ris_uvaa.ENV_ID, ris_controller=all_reflect, **TINY)
    env.reset(seed=0)
    for _ in range(TINY["horizon"]):
        _, _, _, _, info = env.step(env.action_space.sample())
        assert info["ris_reflection_split_mean"] == 1.0
    controller = env.unwrapped.parallel_env.simulator.controller
    assert isinstance(controller, AllReflect) and controller.calls == TINY["horizon"]
    parallel = star_ris_uvaa.parallel_env(ris_controller=all_reflect, **TINY)
    assert isinstance(parallel.simulator.controller, AllReflect)
    assert parallel.simulator.controller is not controller, "every env builds its own controller"


def test_the_factory_gets_the_config(all_reflect: str) -> None:
    seen: list[Any] = []
    register_controller("split_from_config", lambda config: seen.append(config) or FixedController(split=0.25))
    try:
        config = ScenarioConfig(ris_controller="split_from_config", **TINY)
        controller = make_controller(config)
        assert seen == [config] and isinstance(controller, FixedController) and controller.split == 0.25
    finally:
        unregister_controller("split_from_config")


def test_an_unregistered_name_is_rejected_with_the_known_names(all_reflect: str) -> None:
    unregister_controller(all_reflect)
    with pytest.raises(
        ValueError, match=r"ris_controller must be one of the strings \['atso', 'cophase', 'random', 'fixed'\]"
    ):
        ScenarioConfig(ris_controller=all_reflect)
    register_controller(all_reflect, lambda config: AllReflect())  # for the fixture's teardown


def test_registration_errors(all_reflect: str) -> None:
    with pytest.raises(ValueError, match="built-in"):
        register_controller("atso", lambda config: AllReflect())
    with pytest.raises(ValueError, match="registered already"):
        register_controller(all_reflect, lambda config: AllReflect())
    register_controller(all_reflect, lambda config: AllReflect(), overwrite=True)
    with pytest.raises(ValueError, match="non-empty string"):
        register_controller("", lambda config: AllReflect())
    with pytest.raises(TypeError, match="callable"):
        register_controller("other", AllReflect())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="cannot be removed"):
        unregister_controller("cophase")
    with pytest.raises(KeyError):
        unregister_controller("never_registered")
