"""The oracle bounds: the full-knowledge search replays the env exactly and never scores below full excitation;
its causal twin decides from the observation history alone."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa.actions import normalised_to_physical
from star_ris_uvaa.oracle import SlotOracle, simulator_copy
from star_ris_uvaa.physics.mobility import UserMotionState
from star_ris_uvaa.scripted_family import FormationPolicy

SMALL = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 12}


def _oracle(kind: str, **options) -> tuple[gym.Env, SlotOracle]:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    return env, SlotOracle(env, FormationPolicy(env.unwrapped.config), kind, **options)


def test_a_simulator_copy_replays_the_env_exactly() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    env.reset(seed=5)
    simulator = env.unwrapped.parallel_env.simulator
    copied = simulator_copy(simulator)
    actions = np.tile([0.7, 3.0, 0.4, 1.0], (3, 1))
    for _ in range(5):
        ours, theirs = simulator.step(actions), copied.step(actions)
        np.testing.assert_array_equal(ours.agent_rewards, theirs.agent_rewards)
        np.testing.assert_array_equal(ours.observation, theirs.observation)
    assert copied.config is simulator.config and copied.rng is not simulator.rng


def test_the_full_oracle_never_scores_below_full_excitation_and_earns_its_score() -> None:
    """Coordinate ascent starts at full excitation and accepts only improvements, on an exact replay of the slot:
    the env pays the chosen score, which is at least what the same move at full excitation pays."""
    env, oracle = _oracle("full")
    observation, _ = env.reset(seed=200_000)
    oracle.reset(200_000)
    gained = 0.0
    for _ in range(SMALL["horizon"]):
        simulator = env.unwrapped.parallel_env.simulator
        action = oracle.act(observation)
        search = oracle.last_search
        assert search is not None and search.score >= search.full_excitation
        full = action.copy()
        full[0::4] = 1.0  # the same move at full excitation
        replay = simulator_copy(simulator).step(normalised_to_physical(full.reshape(-1, 4), env.unwrapped.config))
        observation, reward, _, _, _ = env.step(action)
        assert reward == pytest.approx(search.score, abs=1e-9)
        assert reward >= float(replay.agent_rewards.mean()) - 1e-9
        gained += reward - float(replay.agent_rewards.mean())
        assert search.evaluations >= len(search.move_scores)
    assert gained > 0.0  # the search found something on this episode


def _causal_choices(perturb: str) -> list[np.ndarray]:
    env, oracle = _oracle("causal", draws=2, passes=1)
    observation, _ = env.reset(seed=200_001)
    oracle.reset(200_001)
    choices = []
    for slot in range(6):
        simulator = env.unwrapped.parallel_env.simulator
        if slot == 3:  # the same history, then the env's hidden state changes
            if perturb == "generator":
                simulator.rng = np.random.default_rng(12345)
            elif perturb == "users":
                users = simulator.users
                simulator.users = UserMotionState(
                    users.positions, users.speeds + 3.0, users.directions + 1.0, users.mean_directions
                )
                simulator._packed_users = None
        action = oracle.act(observation)
        choices.append(action)
        if slot == 3 and perturb != "none":
            break
        observation, _, _, _, _ = env.step(action)
    return choices


@pytest.mark.parametrize("perturb", ["generator", "users"])
def test_the_causal_oracle_ignores_the_envs_generator_and_hidden_user_motion(perturb: str) -> None:
    """Neither the slot's true channels (the env's generator) nor the users' true next positions (their hidden
    speed and heading) change the causal oracle's choice."""
    reference, changed = _causal_choices("none"), _causal_choices(perturb)
    for ours, theirs in zip(reference[:4], changed):
        np.testing.assert_array_equal(ours, theirs)


def test_the_full_oracle_does_see_the_true_channels() -> None:
    """The contrast: the full-knowledge oracle's choice follows the env's generator (so the test above can fail)."""
    choices = []
    for generator_seed in (None, 12345):
        env, oracle = _oracle("full", passes=1)
        observation, _ = env.reset(seed=200_001)
        oracle.reset(200_001)
        if generator_seed is not None:
            env.unwrapped.parallel_env.simulator.rng = np.random.default_rng(generator_seed)
        choices.append([oracle.act(observation), oracle.last_search.score])
    assert choices[0][1] != choices[1][1]


def test_bad_oracle_options_are_refused() -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    base = FormationPolicy(env.unwrapped.config)
    with pytest.raises(ValueError, match="oracle kind"):
        SlotOracle(env, base, "prophet")
    with pytest.raises(ValueError, match="draws and horizon"):
        SlotOracle(env, base, "causal", draws=0)
    with pytest.raises(ValueError, match="grid"):
        SlotOracle(env, base, grid=(0.0, 2.0))


def test_without_its_searches_the_oracle_flies_its_base_policy_exactly() -> None:
    """``passes=0`` with the base's own move alone: slot by slot the oracle's action is the base policy's, flown
    on a second env with the same seed (the zero of the split in experiments/oracle_parts.py)."""
    env, oracle = _oracle("causal", passes=0, moves=("formation_predicted",))
    twin = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    base = FormationPolicy(twin.unwrapped.config)
    observation, _ = env.reset(seed=200_002)
    theirs, _ = twin.reset(seed=200_002)
    oracle.reset(200_002)
    for _ in range(SMALL["horizon"]):
        action, expected = oracle.act(observation), base.predict(theirs)[0]
        np.testing.assert_allclose(action, expected, atol=1e-6)
        assert oracle.last_search.evaluations == 1 and set(oracle.last_search.move_scores) == {"formation_predicted"}
        observation, reward, _, _, _ = env.step(action)
        theirs, their_reward, _, _, _ = twin.step(expected)
        assert reward == pytest.approx(their_reward, rel=1e-6)


def test_the_move_search_alone_keeps_full_excitation_and_the_excitation_search_one_move() -> None:
    env, moves_only = _oracle("causal", passes=0, draws=2)
    observation, _ = env.reset(seed=200_003)
    moves_only.reset(200_003)
    for _ in range(6):
        action = moves_only.act(observation)
        np.testing.assert_array_equal(moves_only.last_search.excitation, 1.0)
        assert set(moves_only.last_search.move_scores) <= {"formation_predicted", "formation_observed", "hover"}
        observation, *_ = env.step(action)
    env, excitation_only = _oracle("causal", draws=2, passes=1, moves=("formation_predicted",))
    observation, _ = env.reset(seed=200_003)
    excitation_only.reset(200_003)
    for _ in range(6):
        observation, *_ = env.step(excitation_only.act(observation))
        search = excitation_only.last_search
        assert search.move == "formation_predicted" and search.score >= search.full_excitation
        assert search.evaluations > 1


@pytest.mark.parametrize(
    ("kind", "moves"),
    [("causal", ("formation_true_users",)), ("full", ("hover",)), ("full", ()), ("causal", ("teleport",))],
)
def test_bad_oracle_moves_are_refused(kind: str, moves: tuple[str, ...]) -> None:
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    with pytest.raises(ValueError, match="moves must be a subset"):
        SlotOracle(env, FormationPolicy(env.unwrapped.config), kind, moves=moves)
