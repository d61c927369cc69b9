"""Every algorithm on the real ``StarRisUvaa-v0`` environment, small scenario (skipped without it)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from toy_env import SMALL, single_thread

from sb3_hmcd import HMCD, MADDPG, MASAC, SAL, MultiAgentReplayBuffer, RandomAgent

pytest.importorskip("star_ris_uvaa")

_single_thread = pytest.fixture(autouse=True)(single_thread)

VARIANTS: list[tuple[type, dict[str, Any]]] = [
    (HMCD, {}),
    (HMCD, {"attention": False, "velocity_transition": False}),
    (MASAC, {}),
    (MADDPG, {}),
    (SAL, {}),
    (RandomAgent, {}),
]


def make_env(scenario: dict[str, Any]) -> gym.Env:
    return gym.make("StarRisUvaa-v0", **scenario)


@pytest.mark.parametrize(("cls", "kwargs"), VARIANTS, ids=["hmcd", "hmcd-ablated", "masac", "maddpg", "sal", "random"])
def test_short_learn_on_the_star_ris_env(
    cls: type, kwargs: dict[str, Any], small_scenario: dict[str, Any], tmp_path
) -> None:
    env = make_env(small_scenario)
    params = {} if cls is RandomAgent else {**SMALL, **kwargs}
    model = cls("MlpPolicy", env, seed=0, **params)
    model.learn(40)
    n_uavs = small_scenario["n_uavs"]
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4 * n_uavs,) and env.action_space.contains(action.astype(np.float32))
    if cls is RandomAgent:
        return
    # layout and guidance come from the env's attributes
    unwrapped = env.unwrapped
    assert model.n_agents == n_uavs == unwrapped.n_agents  # type: ignore[attr-defined]
    assert model.observation_layout == unwrapped.observation_layout  # type: ignore[attr-defined]
    if cls is HMCD:  # eq. 29's guidance, HMCD's own
        assert model.velocity_guidance == pytest.approx(unwrapped.velocity_guidance)  # type: ignore[attr-defined]
    buffer = model.replay_buffer
    assert isinstance(buffer, MultiAgentReplayBuffer)
    stored = buffer.agent_rewards[: buffer.pos, 0]
    np.testing.assert_allclose(stored.mean(axis=1), buffer.rewards[: buffer.pos, 0], rtol=1e-4, atol=1e-5)
    model.save(tmp_path / "model")
    loaded = cls.load(tmp_path / "model", env=make_env(small_scenario))
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], action)


def test_hmcd_flies_the_env_energy_optimal_speed_at_first(small_scenario: dict[str, Any]) -> None:
    """zeta = 0 at the start of training: the stored speeds sit around the env's v_me."""
    env = make_env(small_scenario)
    model = HMCD("MlpPolicy", env, seed=0, **{**SMALL, "learning_starts": 1000})
    model.learn(60)
    guidance = env.unwrapped.velocity_guidance  # type: ignore[attr-defined]
    buffer = model.replay_buffer
    assert buffer is not None
    normalised = buffer.actions[:20, 0].reshape(20, -1, 4)[..., guidance["action_index"]]
    speeds = guidance["v_min"] + (normalised + 1) / 2 * (guidance["v_max"] - guidance["v_min"])
    assert abs(speeds.mean() - guidance["v_me"]) < 4 * guidance["sigma"] / np.sqrt(speeds.size) + 0.6


def test_a_warmup_policy_flies_the_warmup_then_the_learner_acts(small_scenario: dict[str, Any], tmp_path) -> None:
    """With ``warmup_policy`` the first ``learning_starts`` stored actions are that policy's own (eq. 29 does
    not touch them), with noise of the stated spread; after the warm-up the learner's actions are stored."""
    from star_ris_uvaa.scripted import make_scripted_policy

    env = make_env(small_scenario)
    scripted = make_scripted_policy("toward_ris", env)
    warmup, steps = 40, 60
    model = HMCD("MlpPolicy", env, seed=0, **{**SMALL, "learning_starts": warmup}, warmup_policy=scripted)
    model.learn(steps)
    buffer = model.replay_buffer
    assert buffer is not None
    observations, actions = buffer.observations[:steps, 0], buffer.actions[:steps, 0]
    expected = np.stack([scripted.predict(obs)[0] for obs in observations])
    np.testing.assert_allclose(actions[:warmup], expected[:warmup], atol=1e-6)
    assert np.abs(actions[warmup:] - expected[warmup:]).max() > 0.1  # the learner, not the script
    model.save(tmp_path / "model")
    assert HMCD.load(tmp_path / "model").warmup_policy is None  # not saved with the model

    noise = 0.05
    noisy = HMCD(
        "MlpPolicy", env, seed=0, **{**SMALL, "learning_starts": warmup}, warmup_policy=scripted, warmup_noise_std=noise
    )
    noisy.learn(warmup)
    assert noisy.replay_buffer is not None
    obs_noisy, act_noisy = noisy.replay_buffer.observations[:warmup, 0], noisy.replay_buffer.actions[:warmup, 0]
    clean = np.stack([scripted.predict(obs)[0] for obs in obs_noisy])
    inside = np.abs(clean) < 1 - 5 * noise  # components the clip at +-1 cannot have changed
    deviations = (act_noisy - clean)[inside]
    # sample std of >= 100 normal draws within 30% of sigma (chi-square tail far below 1e-3)
    assert deviations.size >= 100 and abs(deviations.std() / noise - 1) < 0.3 and abs(deviations.mean()) < noise / 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"warmup_policy": "toward_ris"}, "warmup_policy"), ({"warmup_noise_std": -0.1}, "warmup_noise_std")],
)
def test_bad_warmup_arguments_raise(small_scenario: dict[str, Any], kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        HMCD("MlpPolicy", make_env(small_scenario), **SMALL, **kwargs)


@pytest.mark.parametrize("cls", [HMCD, SAL], ids=["hmcd", "sal"])
def test_learners_split_the_observation_with_phase_features(cls: type, small_scenario: dict[str, Any]) -> None:
    """``observe_phases``: 7 values per UAV block; SAL's local actors see their own block and the users."""
    env = make_env({**small_scenario, "observe_phases": True})
    model = cls("MlpPolicy", env, seed=0, **SMALL)
    model.learn(40)
    assert model.observation_layout == {"per_agent": 7, "shared": 4}
    n_uavs = small_scenario["n_uavs"]
    assert model.observation_space.shape == (7 * n_uavs + 4,)
    action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
    assert env.action_space.contains(action.astype(np.float32))


def test_critics_learn_the_difference_rewards_when_the_buffer_reads_them(small_scenario: dict[str, Any]) -> None:
    """``difference_rewards=True`` in the env and ``agent_rewards_key="difference_rewards"`` in the buffer: each
    agent's stored reward is its difference reward, the team reward stays eq. 21's mean."""
    env = make_env({**small_scenario, "difference_rewards": True})
    seen: list[np.ndarray] = []
    step = env.step

    def recording_step(action: np.ndarray) -> Any:
        result = step(action)
        seen.append(np.asarray(result[-1]["difference_rewards"], dtype=np.float32))
        return result

    env.step = recording_step  # type: ignore[method-assign]
    model = HMCD("MlpPolicy", env, seed=0, replay_buffer_kwargs={"agent_rewards_key": "difference_rewards"}, **SMALL)
    model.learn(30)
    buffer = model.replay_buffer
    assert isinstance(buffer, MultiAgentReplayBuffer)
    stored = buffer.agent_rewards[: buffer.pos, 0]
    np.testing.assert_array_equal(stored, np.array(seen[: buffer.pos]))
    assert not np.allclose(stored.mean(axis=1), buffer.rewards[: buffer.pos, 0], atol=1e-3)

    with pytest.raises(KeyError, match="difference_rewards"):  # the key without the env field
        HMCD(
            "MlpPolicy",
            make_env(small_scenario),
            seed=0,
            replay_buffer_kwargs={"agent_rewards_key": "difference_rewards"},
            **SMALL,
        ).learn(5)
