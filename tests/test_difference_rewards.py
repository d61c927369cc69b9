"""``difference_rewards``: each UAV's eq. 21 reward with its own share of the sum rate, ``R - R_-m``, as the rate term.

``R_-m`` is checked against an independent computation (the same slot flown from a copy of the simulator with
UAV m's excitation weight at 0, under a STAR-RIS controller that does not adapt to the channels), the compiled
kernel against the numpy reference, and the formula against the cases whose answer is known.
"""

from __future__ import annotations

import copy

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.core import UvaaSimulator
from star_ris_uvaa.reward import difference_rewards

SMALL = {"n_uavs": 4, "ris_rows": 2, "ris_cols": 3, "horizon": 10}
RTOL, ATOL = 1e-9, 1e-9


def _actions(sim: UvaaSimulator, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(sim.action_low, sim.action_high)


def _sum_rates_with_each_uav_silenced(sim: UvaaSimulator, actions: np.ndarray) -> np.ndarray:
    """The independent computation: the slot flown again from a copy of ``sim`` with ``I_m = 0``, for each m."""
    sums = []
    for m in range(len(actions)):
        silenced = actions.copy()
        silenced[m, 0] = 0.0
        sums.append(copy.deepcopy(sim).step(silenced).info["rate_bps"])
    return np.array(sums)


@pytest.mark.parametrize("fast_path", [True, False])
@pytest.mark.parametrize("array_model", ["far_field", "exact"])
def test_rates_without_each_uav_equal_the_slot_flown_with_that_uav_silent(fast_path: bool, array_model: str) -> None:
    config = ScenarioConfig(
        **SMALL, ris_controller="fixed", difference_rewards=True, fast_path=fast_path, array_model=array_model
    )
    sim, rng = UvaaSimulator(config), np.random.default_rng(5)
    sim.reset(seed=11)
    for _ in range(4):
        actions = _actions(sim, rng)
        expected_without = _sum_rates_with_each_uav_silenced(sim, actions)
        info = sim.step(actions).info
        rate_term = info["reward_terms"]["rate"]
        expected = info["agent_rewards"] - rate_term * expected_without / info["rate_bps"]
        np.testing.assert_allclose(info["difference_rewards"], expected, rtol=RTOL, atol=ATOL)
        # the rate term is UAV m's own share: lambda_1 (R - R_-m) / R_0 (lambda_1 = 1, R_0 = 1 Mbit/s)
        own_share = (info["rate_bps"] - expected_without) / 1e6
        np.testing.assert_allclose(
            info["difference_rewards"] - (info["agent_rewards"] - rate_term), own_share, rtol=RTOL, atol=ATOL
        )


@pytest.mark.parametrize("array_model", ["far_field", "exact"])
def test_compiled_difference_rewards_match_the_numpy_reference_under_atso(array_model: str) -> None:
    envs = [
        gymnasium.make(star_ris_uvaa.ENV_ID, **SMALL, difference_rewards=True, fast_path=fast, array_model=array_model)
        for fast in (True, False)
    ]
    for env in envs:
        env.reset(seed=3)
        env.action_space.seed(8)
    for _ in range(SMALL["horizon"]):
        fast_info, reference_info = (env.step(env.action_space.sample())[-1] for env in envs)
        np.testing.assert_allclose(
            fast_info["difference_rewards"], reference_info["difference_rewards"], rtol=RTOL, atol=ATOL
        )


def test_a_silent_uav_earns_no_rate_and_a_lone_uav_earns_the_whole_rate() -> None:
    config = ScenarioConfig(**SMALL, difference_rewards=True)
    sim, rng = UvaaSimulator(config), np.random.default_rng(2)
    sim.reset(seed=4)
    actions = _actions(sim, rng)
    actions[1, 0] = 0.0
    info = sim.step(actions).info
    terms = info["reward_terms"]
    # UAV 1 adds nothing to the field, so R_-1 = R: its difference reward is eq. 21's without the rate term
    assert terms["rate"][1] > 0.0
    np.testing.assert_allclose(info["difference_rewards"][1], info["agent_rewards"][1] - terms["rate"][1], atol=1e-12)

    lone = UvaaSimulator(ScenarioConfig(**{**SMALL, "n_uavs": 1}, difference_rewards=True))
    lone.reset(seed=4)
    info = lone.step(np.array([[1.0, 0.0, 0.0, 0.0]])).info
    # with the only UAV silent there is no field, R_-m = 0: the difference reward is eq. 21's
    assert info["rate_bps"] > 0.0
    np.testing.assert_allclose(info["difference_rewards"], info["agent_rewards"], rtol=1e-12)


def test_the_formula_on_known_values() -> None:
    total, rate_term = np.array([3.0, 2.0, -1.0]), np.array([4.0, 4.0, 0.0])
    # R = 4 Mbit/s; R_-m = 3, 5 (UAV 1 cancels the others) and 4 Mbit/s (UAV 2 earns no rate term)
    without = np.array([3e6, 5e6, 4e6])
    np.testing.assert_allclose(difference_rewards(total, rate_term, 4e6, without), [0.0, -3.0, -1.0])
    # no rate: every UAV keeps eq. 21's reward
    np.testing.assert_array_equal(difference_rewards(total, np.zeros(3), 0.0, np.zeros(3)), total)


def test_off_by_default_and_the_env_reward_stays_eq_21() -> None:
    plain, credited = (gymnasium.make(star_ris_uvaa.ENV_ID, **SMALL, difference_rewards=flag) for flag in (False, True))
    for env in (plain, credited):
        env.reset(seed=1)
        env.action_space.seed(1)
    (_, plain_reward, *_, plain_info), (_, reward, *_, info) = (
        env.step(env.action_space.sample()) for env in (plain, credited)
    )
    assert "difference_rewards" not in plain_info
    assert info["difference_rewards"].shape == (SMALL["n_uavs"],)
    assert reward == plain_reward == pytest.approx(float(info["agent_rewards"].mean()))
    np.testing.assert_array_equal(info["agent_rewards"], plain_info["agent_rewards"])


def test_the_field_rejects_a_non_boolean() -> None:
    with pytest.raises(ValueError, match="difference_rewards"):
        ScenarioConfig(difference_rewards="yes")  # type: ignore[arg-type]
