"""The scripted reference policies: what they do to the swarm, and that they plug into SB3's evaluation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.actions import normalised_to_physical
from star_ris_uvaa.scripted import HoverPolicy, TowardRisPolicy, make_scripted_policy


def _episode(policy, env: gym.Env, seed: int) -> tuple[list[dict], float, np.ndarray]:
    observation, info = env.reset(seed=seed)
    start = info["uav_positions"]
    infos, total, done = [], 0.0, False
    while not done:
        action, _ = policy.predict(observation, deterministic=True)
        assert env.action_space.contains(action)
        observation, reward, terminated, truncated, info = env.step(action)
        infos.append(info)
        total += float(reward)
        done = terminated or truncated
    return infos, total, start


def test_positions_decoded_from_the_observation_are_the_uav_positions() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=5)
    policy = HoverPolicy(env.unwrapped.config)
    observation, info = env.reset(seed=1)
    np.testing.assert_allclose(policy.uav_positions(observation), info["uav_positions"], atol=1e-3)  # float32 obs


def test_hover_keeps_every_uav_in_place_at_full_excitation() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=4, horizon=10)
    policy = make_scripted_policy("hover", env)
    infos, _, start = _episode(policy, env, seed=2)
    for info in infos:
        np.testing.assert_allclose(info["uav_positions"], start, atol=1e-9)
        assert not info["out_of_bounds"].any()
        np.testing.assert_allclose(info["reward_terms"]["ris_proximity"], 0.0)  # no displacement
    action, _ = policy.predict(np.zeros(env.observation_space.shape))
    physical = normalised_to_physical(action.reshape(4, 4), env.unwrapped.config)
    np.testing.assert_allclose(physical[:, 0], 1.0)  # I_m = 1
    np.testing.assert_allclose(physical[:, [1, 3]], 0.0, atol=1e-7)  # no motion


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_toward_ris_reaches_its_formation_safely_and_holds_it(seed: int) -> None:
    env = gym.make(star_ris_uvaa.ENV_ID)
    config: ScenarioConfig = env.unwrapped.config
    policy = TowardRisPolicy(config)
    infos, _, start = _episode(policy, env, seed)
    assert not any(info["out_of_bounds"].any() or info["collisions"].any() for info in infos)
    final = infos[-1]["uav_positions"]
    # Every UAV ends on a formation slot: the face of the box nearest the STAR-RIS, the lowest altitude.
    np.testing.assert_allclose(np.sort(final[:, 0]), np.sort(policy.slots[:, 0]), atol=0.01)
    np.testing.assert_allclose(final[:, 1], config.uav_area_y_m[1] - 1.0, atol=0.01)
    np.testing.assert_allclose(final[:, 2], config.uav_altitude_m[0] + 1.0, atol=0.01)
    # Horizontal speed never above the cruise speed v_me; after arrival the UAVs hover.
    tracks = np.stack([start] + [info["uav_positions"] for info in infos])
    horizontal = np.hypot(*np.diff(tracks, axis=0)[..., :2].transpose(2, 0, 1)) / config.slot_s
    assert horizontal.max() <= policy.cruise_speed * (1 + 1e-6)  # float32 actions
    assert policy.cruise_speed == pytest.approx(env.unwrapped._simulator.scenario.max_endurance_speed)
    np.testing.assert_array_equal(horizontal[-10:], 0.0)


def test_an_anchored_formation_flies_to_its_anchor_clipped_into_the_box() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=3, horizon=40)
    config: ScenarioConfig = env.unwrapped.config
    policy = TowardRisPolicy(config, anchor_m=(1500.0, 1400.0, 200.0))  # z above the box: clipped to 90 - 1 m
    infos, _, _ = _episode(policy, env, seed=0)
    final = infos[-1]["uav_positions"]
    np.testing.assert_allclose(np.sort(final[:, 0]), [1498.0, 1500.0, 1502.0], atol=0.01)
    np.testing.assert_allclose(final[:, 1:], np.tile([1400.0, config.uav_altitude_m[1] - 1.0], (3, 1)), atol=0.01)
    assert not any(info["out_of_bounds"].any() for info in infos)
    with pytest.raises(ValueError, match="anchor_m must be three finite coordinates"):
        TowardRisPolicy(config, anchor_m=(1500.0, np.nan, 70.0))


def test_the_shuttling_hold_saves_energy_and_stays_safe() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=4, horizon=40)
    config: ScenarioConfig = env.unwrapped.config
    hover_infos, _, _ = _episode(TowardRisPolicy(config), env, seed=3)
    shuttle = TowardRisPolicy(config, hold="shuttle")
    infos, _, _ = _episode(shuttle, env, seed=3)
    assert not any(info["out_of_bounds"].any() or info["collisions"].any() for info in infos)
    tracks = np.stack([info["uav_positions"] for info in infos[-10:]])
    np.testing.assert_allclose(np.ptp(tracks[..., 0], axis=0), shuttle.cruise_speed * config.slot_s, rtol=1e-4)
    np.testing.assert_allclose(np.ptp(tracks[..., 1:], axis=0), 0.0, atol=1e-3)  # y and z held (float32 actions)
    energy = [np.mean([info["energy_j"] for info in run[-10:]]) for run in (hover_infos, infos)]
    assert energy[1] < 0.8 * energy[0]  # P(v_me) = 126 W against the hover power P(0) = 168.5 W (eq. 14)
    with pytest.raises(ValueError, match="hold must be one of"):
        TowardRisPolicy(config, hold="orbit")


def test_toward_ris_beats_hover_which_beats_random_on_the_shared_seeds() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID)
    rng = np.random.default_rng(0)

    class Uniform:
        def predict(self, observation, deterministic=True):
            return rng.uniform(-1, 1, env.action_space.shape).astype(np.float32), None

    seeds = range(100_000, 100_004)
    returns = {
        name: np.mean([_episode(policy, env, seed)[1] for seed in seeds])
        for name, policy in {
            "toward_ris": make_scripted_policy("toward_ris", env),
            "hover": make_scripted_policy("hover", env),
            "random": Uniform(),
        }.items()
    }
    assert returns["toward_ris"] > 1.3 * returns["hover"] > 1.3 * returns["random"]


def test_scripted_policies_work_with_sb3_evaluation_on_vector_envs() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=3, horizon=5)
    policy = make_scripted_policy("toward_ris", env)
    mean, _ = evaluate_policy(policy, env, n_eval_episodes=2)  # type: ignore[arg-type]
    assert np.isfinite(mean)
    batch = np.zeros((4, *env.observation_space.shape), dtype=np.float32)
    actions, state = policy.predict(batch)
    assert actions.shape == (4, *env.action_space.shape) and state is None


def test_bad_arguments_are_clear_errors() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=2)
    with pytest.raises(ValueError, match="unknown scripted policy 'orbit'"):
        make_scripted_policy("orbit", env)
    with pytest.raises(ValueError, match="needs an env of star_ris_uvaa"):
        make_scripted_policy("hover", object())
    with pytest.raises(ValueError, match="spacing_m must be > 0"):
        TowardRisPolicy(env.unwrapped.config, spacing_m=0.0)
    with pytest.raises(ValueError, match="margin_m=60"):
        TowardRisPolicy(env.unwrapped.config, margin_m=60.0)
