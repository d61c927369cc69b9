"""MultiAgentReplayBuffer: per-agent rewards stored, sampled and saved with their transitions."""

# ruff: noqa: NPY002 (SB3's buffers sample from NumPy's global generator, which these tests seed)

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from toy_env import SMALL, ToyUavEnv, single_thread

from sb3_hmcd import HMCD, MultiAgentReplayBuffer

_single_thread = pytest.fixture(autouse=True)(single_thread)

N_AGENTS = 3
OBS = spaces.Box(-np.inf, np.inf, (5,), np.float32)
ACT = spaces.Box(-1.0, 1.0, (4 * N_AGENTS,), np.float32)


def _fill(buffer: ReplayBuffer, n_steps: int, n_envs: int) -> None:
    """Transitions whose observation, action and rewards all encode the same id."""
    for step in range(n_steps):
        ids = step * n_envs + np.arange(n_envs, dtype=np.float32)
        obs = np.repeat(ids[:, None], OBS.shape[0], axis=1)
        actions = np.repeat((ids[:, None] % 7) / 7.0, ACT.shape[0], axis=1)
        agent_rewards = ids[:, None] * 10.0 + np.arange(N_AGENTS)[None, :]
        infos = [{"agent_rewards": agent_rewards[i]} for i in range(n_envs)]
        buffer.add(obs, obs + 0.5, actions, agent_rewards.mean(axis=1), np.zeros(n_envs), infos)


@pytest.mark.parametrize("n_envs", [1, 3])
def test_samples_keep_agent_rewards_with_their_transition(n_envs: int) -> None:
    buffer = MultiAgentReplayBuffer(100, OBS, ACT, device="cpu", n_envs=n_envs, n_agents=N_AGENTS)
    _fill(buffer, 20, n_envs)
    np.random.seed(0)
    samples = buffer.sample(256)
    ids = samples.observations[:, 0].numpy()
    expected = ids[:, None] * 10.0 + np.arange(N_AGENTS)[None, :]
    assert samples.agent_rewards.shape == (256, N_AGENTS)
    np.testing.assert_allclose(samples.agent_rewards.numpy(), expected)
    np.testing.assert_allclose(samples.rewards.numpy()[:, 0], expected.mean(axis=1), rtol=1e-6)
    np.testing.assert_allclose(samples.next_observations[:, 0].numpy(), ids + 0.5)
    # Every env contributed: the env index really varies when n_envs > 1.
    assert len(np.unique(ids.astype(int) % n_envs)) == n_envs


@pytest.mark.parametrize("n_envs", [1, 3])
def test_sampling_consumes_the_global_generator_like_sb3(n_envs: int) -> None:
    """Replaying the env-index draw must leave NumPy's generator where SB3's buffer leaves it."""
    ours = MultiAgentReplayBuffer(100, OBS, ACT, device="cpu", n_envs=n_envs, n_agents=N_AGENTS)
    plain = ReplayBuffer(100, OBS, ACT, device="cpu", n_envs=n_envs)
    _fill(ours, 10, n_envs)
    _fill(plain, 10, n_envs)
    np.random.seed(1)
    a = ours.sample(32)
    after_ours = np.random.random()
    np.random.seed(1)
    b = plain.sample(32)
    after_plain = np.random.random()
    assert after_ours == after_plain
    np.testing.assert_array_equal(a.observations.numpy(), b.observations.numpy())


def test_memory_efficient_variant() -> None:
    buffer = MultiAgentReplayBuffer(
        50, OBS, ACT, device="cpu", n_agents=N_AGENTS, optimize_memory_usage=True, handle_timeout_termination=False
    )
    _fill(buffer, 30, 1)
    samples = buffer.sample(64)
    np.testing.assert_allclose(samples.agent_rewards[:, 0].numpy(), samples.observations[:, 0].numpy() * 10.0)


def test_missing_agent_rewards_raises_or_broadcasts() -> None:
    obs = np.zeros((1, 5), np.float32)
    action = np.zeros((1, 4 * N_AGENTS), np.float32)
    strict = MultiAgentReplayBuffer(10, OBS, ACT, device="cpu", n_agents=N_AGENTS)
    with pytest.raises(KeyError, match="agent_rewards"):
        strict.add(obs, obs, action, np.array([1.0]), np.array([0.0]), [{}])
    lenient = MultiAgentReplayBuffer(10, OBS, ACT, device="cpu", n_agents=N_AGENTS, broadcast_missing_rewards=True)
    lenient.add(obs, obs, action, np.array([2.5]), np.array([0.0]), [{}])
    np.testing.assert_array_equal(lenient.agent_rewards[0, 0], [2.5] * N_AGENTS)
    single = MultiAgentReplayBuffer(10, OBS, spaces.Box(-1, 1, (4,)), device="cpu", n_agents=1)
    single.add(obs, obs, np.zeros((1, 4)), np.array([-1.0]), np.array([0.0]), [{}])
    assert single.agent_rewards[0, 0, 0] == -1.0


@pytest.mark.parametrize(
    ("value", "error"),
    [(np.zeros(N_AGENTS + 1), "shape"), (np.array([0.0, np.nan, 1.0]), "Non-finite")],
)
def test_bad_agent_rewards_raise(value: np.ndarray, error: str) -> None:
    buffer = MultiAgentReplayBuffer(10, OBS, ACT, device="cpu", n_agents=N_AGENTS)
    obs = np.zeros((1, 5), np.float32)
    with pytest.raises(ValueError, match=error):
        buffer.add(obs, obs, np.zeros((1, 4 * N_AGENTS)), np.array([0.0]), np.array([0.0]), [{"agent_rewards": value}])
    assert buffer.pos == 0


@pytest.mark.parametrize("n_agents", [None, 0, 2.5])
def test_n_agents_is_required(n_agents: object) -> None:
    with pytest.raises(ValueError, match="n_agents"):
        MultiAgentReplayBuffer(10, OBS, ACT, device="cpu", n_agents=n_agents)  # type: ignore[arg-type]


def test_default_buffer_stores_env_rewards_and_round_trips(tmp_path) -> None:
    env = ToyUavEnv(n_uavs=2)
    model = HMCD("MlpPolicy", env, seed=0, **SMALL)
    model.learn(50)
    buffer = model.replay_buffer
    assert isinstance(buffer, MultiAgentReplayBuffer)
    stored = buffer.agent_rewards[: buffer.pos, 0]
    # The toy env's scalar reward is the mean of its per-agent rewards.
    np.testing.assert_allclose(stored.mean(axis=1), buffer.rewards[: buffer.pos, 0], rtol=1e-5, atol=1e-6)
    assert np.ptp(stored, axis=1).max() > 0  # agents are rewarded differently

    path = tmp_path / "buffer.pkl"
    model.save_replay_buffer(path)
    other = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), seed=1, **SMALL)
    other.load_replay_buffer(path)
    loaded = other.replay_buffer
    assert isinstance(loaded, MultiAgentReplayBuffer)
    assert loaded.pos == buffer.pos and loaded.n_agents == 2
    np.testing.assert_array_equal(loaded.agent_rewards, buffer.agent_rewards)
    np.testing.assert_array_equal(loaded.actions, buffer.actions)
    other.learn(20, reset_num_timesteps=False)  # trains on the loaded buffer
