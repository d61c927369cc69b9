"""The normalised joint action in its two frames, and eq. 29's blend in each."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import star_ris_uvaa
from sb3_hmcd.hmcd.velocity import VelocityGuidance, blend_velocity
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.actions import normalised_to_physical, physical_action_bounds, physical_to_normalised
from star_ris_uvaa.scripted import TowardRisPolicy

POLAR, CARTESIAN = ScenarioConfig(n_uavs=3), ScenarioConfig(n_uavs=3, horizontal_action="cartesian")


@pytest.mark.parametrize("config", [POLAR, CARTESIAN], ids=["polar", "cartesian"])
def test_physical_actions_survive_the_round_trip(config: ScenarioConfig) -> None:
    rng = np.random.default_rng(0)
    low, high = physical_action_bounds(config)
    physical = low + rng.random((50, 3, 4)) * (high - low)
    back = normalised_to_physical(physical_to_normalised(physical, config), config)
    np.testing.assert_allclose(back[..., [0, 1, 3]], physical[..., [0, 1, 3]], atol=1e-9)
    heading_error = np.angle(np.exp(1j * (back[..., 2] - physical[..., 2])))
    np.testing.assert_allclose(heading_error, 0.0, atol=1e-9)


def test_cartesian_components_are_velocities_and_the_centre_hovers() -> None:
    action = np.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.5, -1.0], [0.0, -0.3, 0.4, 0.2], [0.0, 1.0, 1.0, 0.0]])
    config = ScenarioConfig(n_uavs=4, horizontal_action="cartesian")
    physical = normalised_to_physical(action, config)
    np.testing.assert_allclose(physical[:, 1], [0.0, 10.0, 10.0, 20.0])  # |v| = 20 |a|, clipped to v_max
    np.testing.assert_allclose(physical[1:, 2], [np.pi / 2, np.arctan2(0.4, -0.3), np.pi / 4])
    np.testing.assert_allclose(physical[:, 3], [0.0, -5.0, 1.0, 0.0])
    np.testing.assert_allclose(physical[:, 0], [1.0, 0.75, 0.5, 0.5])  # I_m is affine in both frames


def test_the_cartesian_env_flies_what_the_polar_env_flies_for_the_same_physical_actions() -> None:
    tracks = {}
    for frame in ("polar", "cartesian"):
        env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=4, horizon=30, horizontal_action=frame)
        policy = TowardRisPolicy(env.unwrapped.config)
        observation, _ = env.reset(seed=5)
        track = []
        for _ in range(30):
            observation, _, _, _, info = env.step(policy.predict(observation)[0])
            track.append(info["uav_positions"])
        tracks[frame] = np.array(track)
    np.testing.assert_allclose(tracks["cartesian"], tracks["polar"], atol=1e-3)
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=2, horizontal_action="cartesian")
    _, info = env.reset(seed=1)
    start = info["uav_positions"]
    hover = np.tile([1.0, 0.0, 0.0, 0.0], 2)
    np.testing.assert_allclose(env.step(hover)[-1]["uav_positions"], start, atol=1e-12)
    assert env.unwrapped.velocity_guidance["frame"] == "cartesian"


def _guidance(frame: str) -> VelocityGuidance:
    guidance = {"action_index": 1, "v_min": 0.0, "v_max": 20.0, "v_me": 10.21, "sigma": 1.0, "frame": frame}
    return VelocityGuidance.from_dict(guidance, 4)


def test_cartesian_blend_keeps_the_heading_and_sets_the_blended_speed() -> None:
    guidance = _guidance("cartesian")
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (64, 3 * 4))
    actions[0, 1:3] = 0.0  # no heading: the guidance flies along +x
    blended, speed = blend_velocity(actions, 0.25, guidance, 3, 4, rng=np.random.default_rng(2))
    before, after = actions.reshape(64, 3, 4), blended.reshape(64, 3, 4)
    np.testing.assert_array_equal(after[..., [0, 3]], before[..., [0, 3]])
    np.testing.assert_allclose(20.0 * np.hypot(after[..., 1], after[..., 2]), speed, rtol=1e-12)
    moving = np.hypot(before[..., 1], before[..., 2]) > 0
    cross = before[..., 1] * after[..., 2] - before[..., 2] * after[..., 1]
    np.testing.assert_allclose(cross[moving], 0.0, atol=1e-12)  # parallel ...
    assert np.all((before[..., 1] * after[..., 1] + before[..., 2] * after[..., 2])[moving] >= 0)  # ... same way
    np.testing.assert_allclose(after[0, 0, 1:3], [speed[0, 0] / 20.0, 0.0])
    v_policy = np.clip(20.0 * np.hypot(before[..., 1], before[..., 2]), 0.0, 20.0)
    expected = np.clip(0.25 * v_policy + 0.75 * (10.21 + np.random.default_rng(2).standard_normal((64, 3))), 0, 20)
    np.testing.assert_allclose(speed, expected, rtol=1e-12)


def test_zeta_one_flies_the_policy_in_both_frames() -> None:
    rng = np.random.default_rng(3)
    actions = rng.uniform(-0.7, 0.7, (8, 2 * 4))
    for frame in ("polar", "cartesian"):
        blended, _ = blend_velocity(actions, 1.0, _guidance(frame), 2, 4, rng=rng)
        np.testing.assert_allclose(blended, actions, atol=1e-12)


def test_bad_frames_are_clear_errors() -> None:
    with pytest.raises(ValueError, match="horizontal_action must be one of"):
        ScenarioConfig(horizontal_action="spherical")
    guidance = {"action_index": 3, "v_min": 0.0, "v_max": 20.0, "v_me": 10.0, "sigma": 1.0, "frame": "cartesian"}
    with pytest.raises(ValueError, match="leaves no room for v_y"):
        VelocityGuidance.from_dict(guidance, 4)
    with pytest.raises(ValueError, match=r"velocity_guidance\['frame'\]"):
        VelocityGuidance.from_dict({**guidance, "action_index": 1, "frame": "radial"}, 4)
