"""``velocity_exponent``: the Cartesian frame's power map from normalised actions to velocities, and eq. 29's
guidance through it."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from sb3_hmcd.hmcd.velocity import VelocityGuidance, blend_velocity
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.actions import normalised_to_physical, physical_to_normalised

CUBIC = ScenarioConfig(velocity_exponent=3.0)


def test_the_cubic_map_at_known_actions() -> None:
    actions = np.array([[1.0, 0.1, 0.0, 0.5], [0.0, 0.6, 0.8, -0.2], [0.5, 0.0, 0.0, 0.0]])
    physical = normalised_to_physical(actions, CUBIC)
    # (v_x, v_y) = v_max r^2 (a_1, a_2): 20 m/s x 0.1^3 = 2 cm/s; r = 1 flies v_max; omega = 5 m/s x a^3
    np.testing.assert_allclose(physical[:, 1], [0.02, 20.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(physical[1, 2], math.atan2(0.8, 0.6), atol=1e-12)
    np.testing.assert_allclose(physical[:, 3], [5.0 * 0.125, -5.0 * 0.008, 0.0], atol=1e-12)
    np.testing.assert_allclose(physical[:, 0], [1.0, 0.5, 0.75])  # the excitation stays affine


def test_exponent_one_is_the_linear_map() -> None:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (50, 8, 4))
    linear = normalised_to_physical(actions, ScenarioConfig(velocity_exponent=1.0))
    np.testing.assert_allclose(np.hypot(*(20.0 * actions[..., 1:3]).transpose(2, 0, 1)).clip(max=20.0), linear[..., 1])
    np.testing.assert_allclose(5.0 * actions[..., 3], linear[..., 3], atol=1e-12)


@pytest.mark.parametrize("exponent", [1.0, 2.0, 3.0])
def test_physical_to_normalised_inverts_the_map_inside_the_unit_disc(exponent: float) -> None:
    config = ScenarioConfig(velocity_exponent=exponent)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1.0, 1.0, (200, 8, 4))
    actions[..., 1:3] *= (
        rng.uniform(0.0, 1.0, (200, 8, 1)) / np.maximum(np.hypot(actions[..., 1], actions[..., 2]), 1.0)[..., None]
    )
    round_trip = physical_to_normalised(normalised_to_physical(actions, config), config)
    np.testing.assert_allclose(round_trip, actions, atol=1e-9)


def test_the_polar_frame_refuses_an_exponent() -> None:
    with pytest.raises(ValueError, match=r"velocity_exponent=3\.0 needs horizontal_action=.cartesian."):
        ScenarioConfig(velocity_exponent=3.0, horizontal_action="polar")
    with pytest.raises(ValueError, match="velocity_exponent"):
        ScenarioConfig(velocity_exponent=0.5)


def test_a_small_action_moves_a_uav_by_centimetres() -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, velocity_exponent=3.0, n_uavs=2, ris_rows=2, ris_cols=3)
    env.reset(seed=0)
    before = env.unwrapped._simulator.positions.copy()
    action = np.tile(np.array([1.0, 0.1, 0.0, 0.0], dtype=np.float32), 2)
    info = env.step(action)[-1]
    moved = info["uav_positions"] - before
    np.testing.assert_allclose(moved[:, 0], 0.02 * env.unwrapped.config.slot_s, atol=1e-6)
    np.testing.assert_allclose(moved[:, 1:], 0.0, atol=1e-9)
    assert env.unwrapped.velocity_guidance["exponent"] == 3.0


def _guidance(exponent: float) -> VelocityGuidance:
    values = {"action_index": 1, "v_min": 0.0, "v_max": 20.0, "v_me": 10.0, "sigma": 0.0, "frame": "cartesian"}
    return VelocityGuidance.from_dict({**values, "exponent": exponent}, agent_action_dim=4)


def test_the_guidance_reads_and_writes_speeds_through_the_exponent() -> None:
    guidance = _guidance(3.0)
    blocks = np.array([[0.0, 0.6, 0.8, 0.0], [0.0, 0.3, 0.4, 0.0]])
    np.testing.assert_allclose(guidance.speeds(blocks), [20.0, 20.0 * 0.5**3])
    # zeta = 0 flies the guidance speed v_me = 10 m/s: the action's length is (10 / 20)^(1/3), its heading kept
    blended, speed = blend_velocity(blocks.reshape(1, -1), 0.0, guidance, n_agents=2, agent_action_dim=4)
    np.testing.assert_allclose(speed, [[10.0, 10.0]])
    horizontal = blended.reshape(2, 4)[:, 1:3]
    np.testing.assert_allclose(np.hypot(horizontal[:, 0], horizontal[:, 1]), 0.5 ** (1.0 / 3.0))
    np.testing.assert_allclose(horizontal[:, 1] / horizontal[:, 0], [4.0 / 3.0, 4.0 / 3.0])
    # and the env flies that blended action at 10 m/s
    flown = normalised_to_physical(blended.reshape(2, 4), CUBIC)
    np.testing.assert_allclose(flown[:, 1], [10.0, 10.0])


@pytest.mark.parametrize(
    ("exponent", "frame"),
    [(0.5, "cartesian"), (math.inf, "cartesian"), ("3", "cartesian"), (True, "cartesian"), (3.0, "polar")],
)
def test_the_guidance_refuses_a_bad_exponent(exponent: object, frame: str) -> None:
    values = {"action_index": 1, "v_min": 0.0, "v_max": 20.0, "v_me": 10.0, "sigma": 1.0, "frame": frame}
    with pytest.raises(ValueError, match=r"velocity_guidance\['exponent'\]"):
        VelocityGuidance.from_dict({**values, "exponent": exponent}, agent_action_dim=4)
