"""The PettingZoo views are strict about what they are given and hand each agent data of its own.

A step takes one action of shape ``(4,)`` for each live agent in a mapping; anything else raises an error
naming the agent (or the type) before the state changes. Each agent's observation and info dict are its
own. PettingZoo's API tests pass in every action frame.
"""

from __future__ import annotations

import types
from collections import OrderedDict
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import api_test, parallel_api_test

import star_ris_uvaa

SMALL: dict[str, Any] = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
FRAMES = [
    {"horizontal_action": "cartesian"},
    {"horizontal_action": "polar"},
    {"horizontal_action": "cartesian", "normalised_actions": True},
    {"horizontal_action": "polar", "normalised_actions": True},
]
FRAME_IDS = ["cartesian", "polar", "cartesian-normalised", "polar-normalised"]
GOOD = {"uav_0": [0.5, 3.0, 1.0, -1.0], "uav_1": [1.0, -2.0, 0.5, 0.0], "uav_2": [0.2, 0.1, -0.7, 0.9]}


def _good() -> dict[str, np.ndarray]:
    return {agent: np.array(action) / 4.0 for agent, action in GOOD.items()}  # inside every frame's box


def _with(agent: str, value: Any) -> dict[str, Any]:
    return {**_good(), agent: value}


#: (actions, error type, a regular expression of the message).
BAD_ACTIONS: list[tuple[Any, type[Exception], str]] = [
    ([np.zeros(4)] * 3, TypeError, r"actions must be a dict .* got list"),
    (np.zeros((3, 4)), TypeError, r"actions must be a dict .* got ndarray"),
    (None, TypeError, r"actions must be a dict .* got NoneType"),
    ({**_good(), "uav_9": np.zeros(4)}, ValueError, r"actions given for unknown agents \['uav_9'\]"),
    ({**_good(), "uav0": np.zeros(4)}, ValueError, r"unknown agents \['uav0'\]"),
    (
        {"uav0": np.zeros(4), "uav_1": np.zeros(4), "uav_2": np.zeros(4)},
        ValueError,
        r"actions missing for agents \['uav_0'\]; actions given for unknown agents \['uav0'\]",
    ),
    ({"uav_0": np.zeros(4), "uav_1": np.zeros(4)}, ValueError, r"actions missing for agents \['uav_2'\]"),
    ({**_good(), 3: np.zeros(4)}, ValueError, r"unknown agents \[3\]"),
    (_with("uav_1", np.zeros((2, 2))), ValueError, r"action of uav_1 must have shape \(4,\), got shape \(2, 2\)"),
    (_with("uav_2", np.zeros(3)), ValueError, r"action of uav_2 must have shape \(4,\), got shape \(3,\)"),
    (_with("uav_0", np.zeros((1, 4))), ValueError, r"action of uav_0 must have shape \(4,\), got shape \(1, 4\)"),
    (_with("uav_1", 0.5), ValueError, r"action of uav_1 must have shape \(4,\), got shape \(\)"),
    ({a: np.zeros(5) for a in GOOD}, ValueError, r"action of uav_0 must have shape \(4,\), got shape \(5,\)"),
    (_with("uav_2", np.zeros(4) + 1j), ValueError, r"action of uav_2 must hold real numbers"),
    (_with("uav_1", ["0.1", "0.2", "0.3", "0.4"]), ValueError, r"action of uav_1 must hold real numbers"),
    (_with("uav_0", None), ValueError, r"action of uav_0 must hold real numbers"),
    ({a: np.array([True, False, True, False]) for a in GOOD}, ValueError, r"action of uav_0 must hold real numbers"),
    (
        _with("uav_1", np.array([0.5, np.inf, 0.0, 0.0])),
        ValueError,
        r"actions of UAV\(s\) \[1\] contain NaN or infinite values \(agents \['uav_1'\]\)",
    ),
    (_with("uav_2", np.array([np.nan, 0.0, 0.0, 0.0])), ValueError, r"\(agents \['uav_2'\]\)"),
]


@pytest.mark.parametrize("frame", FRAMES, ids=FRAME_IDS)
def test_bad_actions_raise_naming_the_agent_and_leave_the_state_untouched(frame: dict[str, Any]) -> None:
    env = star_ris_uvaa.parallel_env(**SMALL, **frame)
    twin = star_ris_uvaa.parallel_env(**SMALL, **frame)
    assert data_equivalence(env.reset(seed=3), twin.reset(seed=3))
    for actions, error, message in BAD_ACTIONS:
        with pytest.raises(error, match=message):
            env.step(actions)
        assert env.simulator.slot == twin.simulator.slot and env.agents == twin.agents
        assert data_equivalence(env.step(_good()), twin.step(_good()))


def test_any_mapping_in_any_key_order_is_accepted() -> None:
    env = star_ris_uvaa.parallel_env(**SMALL)
    twin = star_ris_uvaa.parallel_env(**SMALL)
    env.reset(seed=0)
    twin.reset(seed=0)
    good = _good()
    reordered = OrderedDict(reversed(list(good.items())))
    as_lists = {agent: action.tolist() for agent, action in good.items()}
    for other in (reordered, types.MappingProxyType(good), as_lists):
        assert data_equivalence(env.step(other), twin.step(good))


def test_each_agent_gets_an_observation_and_an_info_of_its_own() -> None:
    env = star_ris_uvaa.parallel_env(**SMALL)
    observations, infos = env.reset(seed=0)
    observations["uav_1"][0] = 9.0
    infos["uav_1"]["extra"] = 1
    assert observations["uav_0"][0] != 9.0 and "extra" not in infos["uav_0"]
    kept = observations["uav_0"].copy()
    observations, _, _, _, infos = env.step(_good())
    state = env.state()
    first = {agent: observation.copy() for agent, observation in observations.items()}
    observations["uav_2"][:] = -1.0
    infos["uav_2"]["rate_bps"] = -1.0
    infos["uav_2"]["reward_terms"]["rate"] = None
    infos["uav_2"]["constraints"]["qos_k_17g"] = "changed"
    for agent in ("uav_0", "uav_1"):
        np.testing.assert_array_equal(observations[agent], first[agent])
        np.testing.assert_array_equal(observations[agent], state)
        assert infos[agent]["rate_bps"] >= 0.0
        assert isinstance(infos[agent]["reward_terms"]["rate"], np.ndarray)
        assert isinstance(infos[agent]["constraints"]["qos_k_17g"], bool)
    assert all(observation.flags.writeable for observation in observations.values())
    # The arrays inside the info dicts are shared between the agents, so no agent may write into them.
    for array in (infos["uav_0"]["energy_j"], infos["uav_1"]["uav_positions"], infos["uav_0"]["reward_terms"]["rate"]):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 0.0
    env.step(_good())
    assert kept[0] != 9.0 and not np.array_equal(first["uav_0"], env.state())  # later steps write elsewhere


@pytest.mark.parametrize("frame", FRAMES, ids=FRAME_IDS)
def test_pettingzoo_api_tests_pass_in_every_frame(frame: dict[str, Any]) -> None:
    parallel_api_test(star_ris_uvaa.parallel_env(**SMALL, **frame), num_cycles=30)
    api_test(star_ris_uvaa.env(**SMALL, **frame), num_cycles=30)
