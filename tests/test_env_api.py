"""API conformance of the two envs: Gymnasium / SB3 / PettingZoo checkers, registration, seeding,
pickling, vectorisation and the episode protocol."""

from __future__ import annotations

import importlib
import multiprocessing
import pickle
import warnings
from typing import Any

import cloudpickle
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import parallel_api_test, parallel_seed_test
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import SubprocVecEnv

import star_ris_uvaa
from star_ris_uvaa.physics.energy import max_endurance_speed

PATHS = [True, False]
PATH_IDS = ["fast", "reference"]


def run_episode(env: gymnasium.Env, seed: int, steps: int, action_seed: int = 0) -> list[tuple[Any, ...]]:
    """Reset with ``seed`` and take ``steps`` actions drawn from a generator seeded with ``action_seed``."""
    observation, info = env.reset(seed=seed)
    shape = (steps, *(env.action_space.shape or ()))
    actions = np.random.default_rng(action_seed).uniform(-1.2, 1.2, shape)
    out: list[tuple[Any, ...]] = [(observation, info)]
    for action in actions:
        out.append(env.step(action))
    return out


@pytest.mark.parametrize("fast_path", PATHS, ids=PATH_IDS)
def test_gymnasium_env_checker(small_scenario: dict[str, Any], fast_path: bool) -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, fast_path=fast_path, **small_scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gymnasium_check_env(env.unwrapped)  # also renders a "human" env: it warns that there is no display
    unexpected = [w for w in caught if issubclass(w.category, UserWarning) and "interactive" not in str(w.message)]
    assert not unexpected, [str(w.message) for w in unexpected]


@pytest.mark.parametrize("fast_path", PATHS, ids=PATH_IDS)
def test_sb3_env_checker(small_scenario: dict[str, Any], fast_path: bool) -> None:
    env = star_ris_uvaa.StarRisUvaaEnv(fast_path=fast_path, **small_scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env, warn=True)
    assert not [w for w in caught if issubclass(w.category, UserWarning)], [str(w.message) for w in caught]


@pytest.mark.parametrize("fast_path", PATHS, ids=PATH_IDS)
def test_pettingzoo_parallel_api_and_seed_tests(small_scenario: dict[str, Any], fast_path: bool) -> None:
    # num_cycles beyond the horizon (20) also exercises the end of an episode.
    parallel_api_test(star_ris_uvaa.parallel_env(fast_path=fast_path, **small_scenario), num_cycles=60)
    parallel_seed_test(lambda: star_ris_uvaa.parallel_env(fast_path=fast_path, **small_scenario), num_cycles=60)


def test_gymnasium_make_applies_the_config_and_spaces() -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, n_uavs=3, ris_rows=2, ris_cols=3, horizon=7)
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, star_ris_uvaa.StarRisUvaaEnv)
    assert (unwrapped.config.n_uavs, unwrapped.config.n_ris_elements, unwrapped.config.horizon) == (3, 6, 7)
    assert env.observation_space == gymnasium.spaces.Box(-1.0, 1.0, (3 * 3 + 4,), np.float32)
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (4 * 3,), np.float32)
    observation, _ = env.reset(seed=0)
    assert observation.shape == (13,) and observation.dtype == np.float32
    default = gymnasium.make(star_ris_uvaa.ENV_ID)
    assert default.observation_space.shape == (28,) and default.action_space.shape == (32,)
    # Registration is safe to repeat.
    importlib.reload(star_ris_uvaa)
    assert star_ris_uvaa.ENV_ID in gymnasium.registry


def test_parallel_env_spaces_and_agents(small_scenario: dict[str, Any]) -> None:
    env = star_ris_uvaa.parallel_env(**small_scenario)
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2"] and env.agents == []
    config = env.config
    v_max, w_max = config.max_horizontal_speed_mps, config.max_vertical_speed_mps
    # The config's default frame is Cartesian: (I, v_x, v_y, omega) in physical units.
    assert config.horizontal_action == "cartesian" and not env.normalised_actions
    np.testing.assert_allclose(env.action_space("uav_1").low, [0.0, -v_max, -v_max, -w_max], rtol=1e-6)
    np.testing.assert_allclose(env.action_space("uav_1").high, [1.0, v_max, v_max, w_max], rtol=1e-6)
    polar = star_ris_uvaa.parallel_env(horizontal_action="polar", **small_scenario).action_space("uav_2")
    np.testing.assert_allclose(polar.low, [0.0, config.min_horizontal_speed_mps, -np.pi, -w_max], rtol=1e-6)
    np.testing.assert_allclose(polar.high, [1.0, v_max, np.pi, w_max], rtol=1e-6)
    for frame in ("polar", "cartesian"):
        normalised = star_ris_uvaa.parallel_env(normalised_actions=True, horizontal_action=frame, **small_scenario)
        assert normalised.action_space("uav_0") == gymnasium.spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert env.observation_space("uav_2").shape == (13,)
    observations, infos = env.reset(seed=3)
    assert env.agents == env.possible_agents and set(observations) == set(infos) == set(env.agents)
    np.testing.assert_array_equal(env.state(), observations["uav_0"])


def test_learner_facing_attributes(small_scenario: dict[str, Any]) -> None:
    env = star_ris_uvaa.StarRisUvaaEnv(**small_scenario)
    assert env.n_agents == 3 and env.agent_action_dim == 4
    assert env.observation_layout == {"per_agent": 3, "shared": 4}
    guidance = env.velocity_guidance
    assert guidance["action_index"] == 1
    assert guidance["v_me"] == pytest.approx(max_endurance_speed(env.config.rotorcraft), rel=1e-9)
    assert guidance["v_me"] == pytest.approx(10.21, abs=0.01)
    assert (guidance["v_min"], guidance["v_max"]) == (0.0, 20.0) and guidance["sigma"] == 1.0


@pytest.mark.parametrize("controller", ["atso", "random"])
def test_reset_seed_reproduces_the_whole_episode(small_scenario: dict[str, Any], controller: str) -> None:
    """Same seed, same actions: identical observations, rewards and infos (fading, users, ATSO included)."""
    first = run_episode(star_ris_uvaa.StarRisUvaaEnv(ris_controller=controller, **small_scenario), 7, 20)
    env = star_ris_uvaa.StarRisUvaaEnv(ris_controller=controller, **small_scenario)
    run_episode(env, 99, 5)  # a different history before the seeded reset must not matter
    second = run_episode(env, 7, 20)
    assert data_equivalence(first, second)
    third = run_episode(star_ris_uvaa.StarRisUvaaEnv(ris_controller=controller, **small_scenario), 8, 20)
    assert not data_equivalence(first, third)
    # The randomness of every step differs between seeds: rates (fading) and ris_objective (controller).
    rates = [(a[4]["rate_bps"], b[4]["rate_bps"]) for a, b in zip(first[1:], third[1:])]
    assert all(x != y for x, y in rates)


def test_reset_without_seed_continues_the_generator(small_scenario: dict[str, Any]) -> None:
    env = star_ris_uvaa.StarRisUvaaEnv(**small_scenario)
    first = run_episode(env, 5, 3)
    observation, _ = env.reset()
    assert not np.array_equal(observation, first[0][0])


def _parallel_actions(central: star_ris_uvaa.StarRisUvaaEnv, action: np.ndarray, normalised: bool) -> np.ndarray:
    """The per-UAV actions ``(N, 4)`` of the parallel view that fly what ``action`` flies in ``central``."""
    blocks = action.reshape(central.n_agents, 4)
    if normalised:
        return blocks
    physical = central.to_physical(action)
    if central.config.horizontal_action == "cartesian":  # (I, v_x, v_y, omega) with v = v_max a
        physical[:, 1:3] = central.config.max_horizontal_speed_mps * np.clip(blocks[:, 1:3], -1.0, 1.0)
    return physical


@pytest.mark.parametrize("frame", ["cartesian", "polar"])
@pytest.mark.parametrize("normalised", [False, True], ids=["physical", "normalised"])
def test_parallel_and_centralised_envs_agree(small_scenario: dict[str, Any], frame: str, normalised: bool) -> None:
    central = star_ris_uvaa.StarRisUvaaEnv(horizontal_action=frame, **small_scenario)
    parallel = star_ris_uvaa.parallel_env(horizontal_action=frame, normalised_actions=normalised, **small_scenario)
    obs_c, _ = central.reset(seed=4)
    obs_p, _ = parallel.reset(seed=4)
    np.testing.assert_array_equal(obs_c, obs_p["uav_0"])
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-1.1, 1.1, central.action_space.shape)
        per_uav = _parallel_actions(central, action, normalised)
        np.testing.assert_array_equal(parallel.to_physical(per_uav), central.to_physical(action))
        obs_c, reward_c, _, trunc_c, info_c = central.step(action)
        obs_p, rewards_p, _, truncs_p, infos_p = parallel.step({f"uav_{m}": per_uav[m] for m in range(3)})
        np.testing.assert_array_equal(obs_c, obs_p["uav_1"])
        np.testing.assert_allclose([rewards_p[f"uav_{m}"] for m in range(3)], info_c["agent_rewards"], rtol=0)
        assert reward_c == pytest.approx(np.mean(list(rewards_p.values())), rel=1e-12)
        assert data_equivalence(info_c, infos_p["uav_2"]) and trunc_c == truncs_p["uav_0"]


@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps], ids=["pickle", "cloudpickle"])
@pytest.mark.parametrize("fast_path", PATHS, ids=PATH_IDS)
def test_pickle_round_trip_mid_episode_gives_identical_steps(
    small_scenario: dict[str, Any], dumps: Any, fast_path: bool
) -> None:
    env = star_ris_uvaa.StarRisUvaaEnv(fast_path=fast_path, **small_scenario)
    run_episode(env, 11, 5)
    copy = pickle.loads(dumps(env))
    actions = np.random.default_rng(1).uniform(-1, 1, (6, *env.action_space.shape))
    for action in actions:
        assert data_equivalence(env.step(action), copy.step(action))
    parallel = star_ris_uvaa.parallel_env(fast_path=fast_path, **small_scenario)
    parallel.reset(seed=2)
    parallel.step({a: parallel.action_space(a).sample() for a in parallel.agents})
    twin = pickle.loads(dumps(parallel))
    action = {a: np.array([0.5, 3.0, 1.0, -1.0]) for a in parallel.agents}
    assert data_equivalence(parallel.step(action), twin.step(action))


def _make_monitored_env() -> gymnasium.Env:
    return Monitor(star_ris_uvaa.StarRisUvaaEnv(n_uavs=2, ris_rows=2, ris_cols=3, horizon=4))


def test_subproc_vec_env_runs_a_few_steps() -> None:
    # fork (where available) skips re-importing the stack in each worker: seconds instead of tens on 2 cores.
    start_method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    venv = SubprocVecEnv([_make_monitored_env, _make_monitored_env], start_method=start_method)
    try:
        venv.seed(3)
        assert np.asarray(venv.reset()).shape == (2, 10)
        for step in range(6):  # crosses the horizon (4): the VecEnv auto-resets
            stepped, rewards, dones, infos = venv.step(np.zeros((2, 8), dtype=np.float32))
            assert np.asarray(stepped).shape == (2, 10) and rewards.shape == (2,)
            assert all(info["agent_rewards"].shape == (2,) for info in infos)
            np.testing.assert_allclose(rewards, [info["agent_rewards"].mean() for info in infos], rtol=1e-6)
            assert list(dones) == [step == 3] * 2
            if step == 3:
                assert all(info["TimeLimit.truncated"] and "episode" in info for info in infos)
                assert all(info["terminal_observation"].shape == (10,) for info in infos)
    finally:
        venv.close()


def test_truncation_at_the_horizon_and_the_episode_protocol(small_scenario: dict[str, Any]) -> None:
    small_scenario["horizon"] = 5
    central = star_ris_uvaa.StarRisUvaaEnv(**small_scenario)
    central.reset(seed=0)
    flags = [central.step(central.action_space.sample())[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    parallel = star_ris_uvaa.parallel_env(**small_scenario)
    parallel.reset(seed=0)
    for step in range(5):
        actions = {a: parallel.action_space(a).sample() for a in parallel.agents}
        _, _, terminations, truncations, _ = parallel.step(actions)
        assert not any(terminations.values())
        assert all(truncations.values()) == (step == 4)
    assert parallel.agents == []
    with pytest.raises(RuntimeError, match="finished episode"):
        parallel.step({})
    parallel.reset(seed=1)
    assert parallel.agents == parallel.possible_agents


def test_step_before_reset_raises(small_scenario: dict[str, Any]) -> None:
    central = star_ris_uvaa.StarRisUvaaEnv(**small_scenario)
    with pytest.raises(RuntimeError, match=r"step\(\) called before reset\(\)"):
        central.step(np.zeros(central.action_space.shape))
    parallel = star_ris_uvaa.parallel_env(**small_scenario)
    with pytest.raises(RuntimeError):
        parallel.step({a: np.zeros(4) for a in parallel.possible_agents})


def test_bad_action_shapes_and_missing_agents_raise(small_scenario: dict[str, Any]) -> None:
    central = star_ris_uvaa.StarRisUvaaEnv(**small_scenario)
    central.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(12,\)"):
        central.step(np.zeros(11))
    parallel = star_ris_uvaa.parallel_env(**small_scenario)
    parallel.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions missing for agents \['uav_2'\]"):
        parallel.step({"uav_0": np.zeros(4), "uav_1": np.zeros(4)})
    with pytest.raises(ValueError, match=r"action of uav_0 must have shape \(4,\), got shape \(5,\)"):
        parallel.step({a: np.zeros(5) for a in parallel.agents})


def test_sb3_make_vec_env_builds_the_env() -> None:
    """SB3's make_vec_env asks for a render mode ("rgb_array"); the env accepts it and steps as usual."""
    from stable_baselines3.common.env_util import make_vec_env

    vec = make_vec_env("StarRisUvaa-v0", n_envs=2, env_kwargs={"n_uavs": 2, "ris_rows": 2, "ris_cols": 3})
    observations = vec.reset()
    assert observations.shape == (2, 3 * 2 + 4)
    observations, rewards, _, infos = vec.step(np.zeros((2, 8), dtype=np.float32))
    assert rewards.shape == (2,) and infos[0]["agent_rewards"].shape == (2,)
    vec.close()
