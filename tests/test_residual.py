"""The residual action frame (``residual_base``): a zero action flies the base policy, a residual moves each UAV
by exactly the base's move plus its offset, and every view, checker and bad input behaves."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import star_ris_uvaa
from star_ris_uvaa.config import RESIDUAL_BASES, ScenarioConfig
from star_ris_uvaa.episode import RecordEpisode, load_episode
from star_ris_uvaa.residual import ResidualFrame, residual_bounds
from star_ris_uvaa.scripted import SCRIPTED_POLICIES, make_scripted_policy

SMALL: dict[str, Any] = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 12}
#: Wide enough that a few centimetres never meet the box or another UAV's D_min from the random start.
OPEN: dict[str, Any] = {**SMALL, "min_separation_m": 0.0}


def _episode(env: gymnasium.Env, seed: int, actions: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rewards ``(T,)`` and UAV positions ``(T, N, 3)`` of one episode; ``actions(observation, t)`` gives each
    slot's action."""
    observation, _ = env.reset(seed=seed)
    rewards, positions = [], []
    for t in range(env.unwrapped.config.horizon):
        observation, reward, _, _, info = env.step(actions(observation, t))
        rewards.append(reward)
        positions.append(info["uav_positions"])
    return np.array(rewards), np.array(positions)


def test_the_bases_are_the_scripted_policies() -> None:
    assert ("none", *SCRIPTED_POLICIES) == RESIDUAL_BASES


@pytest.mark.parametrize("base", ["best_scripted", "toward_ris", "hover"])
def test_a_zero_residual_flies_the_base_policy(base: str) -> None:
    """The default scenario's episode of the base policy itself, slot for slot (the policy's own actions pass
    through float32 normalised actions, hence micrometres)."""
    residual = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base=base)
    absolute = gymnasium.make(star_ris_uvaa.ENV_ID)
    policy = make_scripted_policy(base, absolute)
    zero = np.zeros(residual.action_space.shape, dtype=np.float32)
    rewards, positions = _episode(residual, 100000, lambda observation, t: zero)
    expected_rewards, expected_positions = _episode(
        absolute, 100000, lambda observation, t: policy.predict(observation, episode_start=np.array([t == 0]))[0]
    )
    np.testing.assert_allclose(positions, expected_positions, atol=1e-4)
    np.testing.assert_allclose(rewards, expected_rewards, rtol=1e-4, atol=1e-3)


def test_a_residual_moves_each_uav_by_the_base_move_plus_its_offset() -> None:
    """On ``hover`` (no move) UAV m moves by exactly ``a[1:4] * residual_offset_m`` and is excited at
    ``clip(1 + a[0] * residual_excitation, 0, 1)``."""
    env = gymnasium.make(
        star_ris_uvaa.ENV_ID, residual_base="hover", residual_offset_m=0.04, residual_excitation=0.5, **OPEN
    )
    _, info = env.reset(seed=3)
    before = info["uav_positions"]
    action = np.array([[-1.0, 0.5, -0.25, 1.0], [0.3, -1.0, 0.0, -0.5], [2.0, 0.0, 3.0, 0.0]], dtype=np.float32)
    physical = env.unwrapped.to_physical(action.reshape(-1))
    np.testing.assert_allclose(physical[:, 0], [0.5, 1.0, 1.0])
    _, _, _, _, info = env.step(action.reshape(-1))
    moved = info["uav_positions"] - before
    expected = np.clip(action[:, 1:], -1.0, 1.0) * 0.04  # out-of-range actions are clipped, like any action
    assert not info["out_of_bounds"].any() and not info["separation_held"].any()
    np.testing.assert_allclose(moved, expected, atol=1e-9)


def test_the_parallel_views_take_the_residual_in_physical_or_normalised_units() -> None:
    config = {**OPEN, "residual_base": "toward_ris", "residual_offset_m": 0.1, "residual_excitation": 0.25}
    physical_view = star_ris_uvaa.parallel_env(**config)
    normalised_view = star_ris_uvaa.parallel_env(normalised_actions=True, **config)
    bounds = residual_bounds(ScenarioConfig(**config))
    np.testing.assert_allclose(physical_view.action_space("uav_0").high, bounds)
    np.testing.assert_allclose(normalised_view.action_space("uav_0").high, np.ones(4))
    fraction = np.array([-0.5, 0.2, -1.0, 0.7])
    for seed in (1, 2):
        _, first = physical_view.reset(seed=seed)
        _, second = normalised_view.reset(seed=seed)
        for _ in range(3):
            *_, first = physical_view.step(dict.fromkeys(physical_view.agents, fraction * bounds))
            *_, second = normalised_view.step(dict.fromkeys(normalised_view.agents, fraction))
            np.testing.assert_allclose(first["uav_0"]["uav_positions"], second["uav_0"]["uav_positions"], atol=1e-12)


def test_reading_a_slots_action_twice_does_not_move_the_base_on() -> None:
    """The base policy is asked once per observation, so ``to_physical`` has no side effect."""
    once = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="best_scripted")
    twice = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="best_scripted")
    action = np.full(once.action_space.shape, 0.3, dtype=np.float32)

    def read_twice(observation: np.ndarray, t: int) -> np.ndarray:
        twice.unwrapped.to_physical(action)
        twice.unwrapped.to_physical(action)
        return action

    np.testing.assert_array_equal(
        _episode(once, 7, lambda observation, t: action)[1], _episode(twice, 7, read_twice)[1]
    )


def test_the_recorder_saves_the_excitation_flown(tmp_path: Path) -> None:
    env = RecordEpisode(gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="hover", **SMALL), tmp_path)
    actions = np.random.default_rng(0).uniform(-1, 1, (SMALL["horizon"], 12)).astype(np.float32)
    _episode(env, 5, lambda observation, t: actions[t])
    excitation = load_episode(env.saved[0]).excitation
    np.testing.assert_allclose(excitation, np.clip(1.0 + actions[:, 0::4], 0.0, 1.0), atol=1e-6)


def test_the_checkers_pass() -> None:
    check_env(gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="toward_ris", **SMALL).unwrapped)
    parallel_api_test(star_ris_uvaa.parallel_env(residual_base="toward_ris", **SMALL), num_cycles=20)


def test_a_residual_frame_has_no_speed_for_eq_29() -> None:
    assert gymnasium.make(star_ris_uvaa.ENV_ID, **SMALL).unwrapped.velocity_guidance is not None
    assert gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="hover", **SMALL).unwrapped.velocity_guidance is None


def test_bad_input_gets_a_clear_error() -> None:
    with pytest.raises(ValueError, match="residual_base must be one of"):
        ScenarioConfig(residual_base="formation")
    with pytest.raises(ValueError, match="residual_offset_m"):
        ScenarioConfig(residual_offset_m=-0.01)
    with pytest.raises(ValueError, match="residual_excitation"):
        ScenarioConfig(residual_excitation=1.5)
    for replaced in ({"horizontal_action": "polar"}, {"velocity_exponent": 3.0}):  # the frame replaces both
        with pytest.raises(ValueError, match=r"residual_base='hover' replaces the action frame.*horizontal_action"):
            ScenarioConfig(residual_base="hover", **replaced)
    with pytest.raises(ValueError, match="must name a scripted policy"):
        ResidualFrame(ScenarioConfig())
    config = ScenarioConfig(residual_base="hover")
    with pytest.raises(ValueError, match="absolute action frame"):
        make_scripted_policy("toward_ris", config)
    frame = ResidualFrame(config)
    with pytest.raises(RuntimeError, match="call reset"):
        frame.physical(np.zeros((config.n_uavs, 4)))
    env = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="hover", **SMALL)
    with pytest.raises(RuntimeError, match="call reset"):
        env.unwrapped.to_physical(np.zeros(12))


def test_hmcd_trains_in_a_residual_frame_without_eq_29_and_says_why_it_needs_that() -> None:
    from sb3_hmcd import HMCD

    env = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="toward_ris", **SMALL)
    with pytest.raises(ValueError, match="velocity_guidance"):
        HMCD("MlpPolicy", env, seed=0)
    model = HMCD("MlpPolicy", env, seed=0, velocity_transition=False, learning_starts=20, batch_size=16)
    model.learn(40)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)


def test_residuals_inside_the_formations_slack_never_meet_the_separation_hold() -> None:
    """``best_scripted``'s neighbours fly ``D_min + 2 cm`` apart: random 2 cm residuals meet the hold, 5 mm ones
    never do, and then keep almost all of the base's reward (docs/learning.md, "The residual frame")."""
    rng = np.random.default_rng(0)
    outcome = {}
    for offset in (0.0, 0.02, 0.005):
        env = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="best_scripted", residual_offset_m=offset)
        env.reset(seed=100000)
        reward = held = 0.0
        for _ in range(100):
            action = rng.uniform(-1.0, 1.0, env.action_space.shape)
            action[0::4] = 0.0
            _, r, _, _, info = env.step(action.astype(np.float32))
            reward, held = reward + r, held + info["separation_held"].sum()
        outcome[offset] = (reward, held)
    assert outcome[0.0][1] == 0 and outcome[0.005][1] == 0 and outcome[0.02][1] > 50
    assert outcome[0.005][0] > 0.99 * outcome[0.0][0] > outcome[0.02][0] / 0.9


@pytest.mark.parametrize("name", ["hmcd", "masac", "sal", "maddpg"])
def test_zero_action_init_starts_every_learner_as_the_base_policy(name: str, tmp_path: Path) -> None:
    """``zero_action_init`` zeroes the actors' mean layer: before any update every deterministic action is 0, so
    the learner flies ``best_scripted``'s episode; the other parameters are SB3's draw for the seed, and the flag
    survives save/load."""
    import torch as th

    import sb3_hmcd

    cls = {"hmcd": sb3_hmcd.HMCD, "masac": sb3_hmcd.MASAC, "sal": sb3_hmcd.SAL, "maddpg": sb3_hmcd.MADDPG}[name]
    extra: dict[str, Any] = {"velocity_transition": False} if name == "hmcd" else {}
    env = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="best_scripted", residual_offset_m=0.005)
    zeroed = cls("MlpPolicy", env, seed=0, policy_kwargs={"zero_action_init": True}, **extra)
    drawn = cls("MlpPolicy", env, seed=0, **extra)
    head = zeroed.policy.actor.mean_head()
    assert not head.weight.any() and head.bias is not None and not head.bias.any()
    assert drawn.policy.actor.mean_head().weight.abs().min() > 0
    mean_names = {f"actor.{n}" for n, p in zeroed.policy.actor.named_parameters() if p is head.weight or p is head.bias}
    for (key, zero_value), drawn_value in zip(zeroed.policy.state_dict().items(), drawn.policy.state_dict().values()):
        if key not in mean_names and not key.startswith("actor_target."):
            assert th.equal(zero_value, drawn_value), key
    rewards, _ = _episode(env, 100000, lambda observation, t: zeroed.predict(observation, deterministic=True)[0])
    base = gymnasium.make(star_ris_uvaa.ENV_ID, residual_base="best_scripted", residual_offset_m=0.005)
    zero = np.zeros(base.action_space.shape, dtype=np.float32)
    expected, _ = _episode(base, 100000, lambda observation, t: zero)
    np.testing.assert_array_equal(rewards, expected)
    zeroed.save(tmp_path / "model")
    assert cls.load(tmp_path / "model").policy.zero_action_init is True
