"""The parametrised scripted family and ``best_scripted``: inside the action space, coherent toward both users,
loaded per scenario, and stronger than ``toward_ris`` on held-out episodes."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import star_ris_uvaa
from experiments.evaluation import HELD_OUT_EVAL_SEED_BASE, eval_seeds, evaluate
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.scripted import SCRIPTED_POLICIES, make_scripted_policy
from star_ris_uvaa.scripted_family import (
    PARAMETERS_FILE,
    SHAPES,
    BestScriptedPolicy,
    FormationMemory,
    FormationParameters,
    FormationPolicy,
    scenario_key,
)

MEMBERS = [
    FormationParameters(),
    FormationParameters(shape="k_coherent", orbit_speed_mps=10.0, orbit_radius_m=3.0, follow_k=0.5),
    FormationParameters(shape="fixed", spacing_m=0.1, excitation_threshold=0.3, excitation_floor=0.0, anchor_z=1.0),
    FormationParameters(anchor_x=0.0, anchor_y=0.0, follow_j=1.0, user_lead=2.0, approach_speed_mps=100.0),
]


def _run(policy, env: gym.Env, seed: int) -> list[dict]:
    observation, _ = env.reset(seed=seed)
    infos, done = [], False
    while not done:
        action, _ = policy.predict(observation)
        assert action.shape == env.action_space.shape and action.dtype == np.float32
        assert env.action_space.contains(action)
        observation, _, _, done, info = env.step(action)
        infos.append(info)
    return infos


@pytest.mark.parametrize("parameters", MEMBERS)
def test_family_members_act_inside_the_action_space_without_collisions(parameters: FormationParameters) -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, n_uavs=5, horizon=30)
    infos = _run(FormationPolicy(env.unwrapped.config, parameters), env, seed=3)
    assert sum(int(np.sum(info["collisions"])) for info in infos) == 0
    final = infos[-1]["uav_positions"]
    gaps = np.linalg.norm(final[:, None] - final[None], axis=-1) + np.eye(5) * 1e9
    assert gaps.min() >= env.unwrapped.config.min_separation_m  # the spacing is raised above D_min


def test_a_batch_of_observations_gets_one_action_per_env_with_its_own_memory() -> None:
    envs = [gym.make(star_ris_uvaa.ENV_ID, n_uavs=3) for _ in range(2)]
    policy = FormationPolicy(envs[0].unwrapped.config)
    observations = np.stack([env.reset(seed=seed)[0] for env, seed in zip(envs, (1, 2))])
    actions, _ = policy.predict(observations)
    assert actions.shape == (2, 12)
    single = FormationPolicy(envs[0].unwrapped.config).predict(observations[1])[0]
    np.testing.assert_array_equal(actions[1], single)


def test_the_coherent_axis_is_perpendicular_to_both_users_phase_gradients() -> None:
    """Along the axis every element has the same phase toward the STAR-RIS (steered) and both users (eq. 3)."""
    policy = FormationPolicy(ScenarioConfig())
    rng = np.random.default_rng(0)
    for _ in range(20):
        centre = policy.scenario.area_low + rng.random(3) * (policy.scenario.area_high - policy.scenario.area_low)
        users = policy.scenario.user_regions[:, 0] + rng.random((2, 2)) * np.ptp(policy.scenario.user_regions, axis=1)
        axis = policy.line_axis(centre, users)
        for user in users:
            towards = np.append(user, 0.0) - centre
            gradient = towards / np.linalg.norm(towards) - (policy.scenario.ris_center - centre) / np.linalg.norm(
                policy.scenario.ris_center - centre
            )
            assert abs(axis @ gradient) < 1e-9
        assert np.linalg.norm(axis) == pytest.approx(1.0)


def test_users_are_predicted_by_the_gauss_markov_mean_step() -> None:
    config = ScenarioConfig()
    policy = FormationPolicy(config, FormationParameters(user_lead=1.0))
    users = np.array([[1500.0, 1440.0], [1500.0, 1550.0]])
    memory = FormationMemory(users - np.array([[2.0, 0.0], [0.0, 0.0]]))
    predicted = policy.predicted_users(users, memory)
    expected_speed = config.user_memory * 2.0 + (1 - config.user_memory) * config.user_mean_speed_mps
    np.testing.assert_allclose(predicted[0], users[0] + [expected_speed * config.slot_s, 0.0])
    np.testing.assert_allclose(predicted[1], users[1])  # a user seen standing still is predicted to stay


def test_parameters_out_of_range_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="spacing_m"):
        FormationParameters(spacing_m=-1.0)
    with pytest.raises(ValueError, match="shape"):
        FormationParameters(shape="circle")
    with pytest.raises(ValueError, match="unknown FormationParameters field"):
        FormationParameters.from_dict({"spread": 1.0})
    assert set(SHAPES) == {"coherent", "k_coherent", "fixed"}


def test_best_scripted_loads_the_parameters_found_for_its_scenario() -> None:
    assert "best_scripted" in SCRIPTED_POLICIES
    entries = json.loads(PARAMETERS_FILE.read_text())["scenarios"]
    for scenario in ({}, {"direct_blockage_db": 10.0}):
        config = ScenarioConfig(**scenario)
        policy = make_scripted_policy("best_scripted", config)
        assert isinstance(policy, BestScriptedPolicy) and policy.parameters_key == scenario_key(config)
        assert vars(policy.parameters) == entries[scenario_key(config)]["parameters"]


def test_best_scripted_names_a_scenario_without_parameters(tmp_path: Path) -> None:
    config = ScenarioConfig(n_uavs=3)
    with pytest.raises(ValueError, match=r"no parameters for the scenario n_uavs=3,.* run `python -m experiments"):
        BestScriptedPolicy(config, strict=True)
    with pytest.warns(UserWarning, match="n_uavs=3"):
        fallback = BestScriptedPolicy(config)
    assert "direct_blockage_db=0" in fallback.parameters_key
    with pytest.raises(ValueError, match="no parameters"):
        BestScriptedPolicy(config, path=tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match=r"bad\.json is not a best_scripted parameters file"):
        BestScriptedPolicy(config, path=tmp_path / "bad.json")


def test_best_scripted_beats_toward_ris_on_held_out_episodes() -> None:
    seeds = eval_seeds(2, HELD_OUT_EVAL_SEED_BASE)
    env = gym.make(star_ris_uvaa.ENV_ID)
    rewards = {
        name: [e["episode_reward"] for e in evaluate(make_scripted_policy(name, env), {}, seeds)]  # type: ignore[arg-type]
        for name in ("toward_ris", "best_scripted")
    }
    assert min(np.subtract(rewards["best_scripted"], rewards["toward_ris"])) > 100.0


def test_the_higher_numbered_of_two_moves_that_would_end_too_close_waits() -> None:
    config = ScenarioConfig(n_uavs=4)
    policy = FormationPolicy(config)
    positions = np.array([[0.0, 0.0, 70.0], [1.0, 0.0, 70.0], [10.0, 0.0, 70.0], [20.0, 0.0, 70.0]])
    arrived = positions.copy()
    arrived[0] = [0.5, 0.0, 65.0]
    arrived[1] = [0.6, 0.2, 65.0]  # 0.22 m from UAV 0's end: it waits
    arrived[2] = [20.0, 0.3, 70.0]  # 0.3 m from UAV 3, which does not move: left to the env's hold
    np.testing.assert_array_equal(policy.waiting(positions, arrived), [False, True, False, False])
    arrived[1] = [0.5, 0.0, 65.0 - config.min_separation_m - 0.02]  # as far as neighbours in the line: flies
    np.testing.assert_array_equal(policy.waiting(positions, arrived), [False, False, False, False])


def _held_after(policy: FormationPolicy, env: gym.Env, seed: int, slot: int) -> int:
    """UAV-slots held by the env's separation hold after ``slot`` in one episode."""
    return sum(int(np.sum(info["separation_held"])) for info in _run(policy, env, seed)[slot:])


def test_the_yield_ends_the_separation_holds_deadlock_of_a_held_out_episode() -> None:
    """On held-out episode 200003 two UAVs of the line, above it, hold each other without the yield."""
    env = gym.make(star_ris_uvaa.ENV_ID)
    found = BestScriptedPolicy(env.unwrapped.config)
    assert found.parameters.separation_yield
    unyielding = FormationPolicy(env.unwrapped.config, dataclasses.replace(found.parameters, separation_yield=False))
    assert _held_after(unyielding, env, 200003, slot=10) > 50
    assert _held_after(found, env, 200003, slot=10) == 0
    with pytest.raises(ValueError, match="separation_yield must be a bool"):
        FormationParameters(separation_yield="yes")  # type: ignore[arg-type]
