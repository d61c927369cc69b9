"""Replay buffer that keeps one reward per agent beside Stable-Baselines3's scalar reward."""

# ruff: noqa: NPY002 (SB3's buffers sample from NumPy's global generator; this module replays its draws)

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

__all__ = ["MultiAgentReplayBuffer", "MultiAgentReplayBufferSamples"]


class MultiAgentReplayBufferSamples(NamedTuple):
    """:class:`~stable_baselines3.common.type_aliases.ReplayBufferSamples` plus ``agent_rewards``."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    #: Per-agent rewards, shape ``(batch_size, n_agents)``.
    agent_rewards: th.Tensor


class MultiAgentReplayBuffer(ReplayBuffer):
    """
    Replay buffer that also stores the per-agent rewards ``r^m`` of each transition (paper eq. 21).

    Stable-Baselines3 only passes a scalar reward through ``env.step`` (``DummyVecEnv``, ``Monitor`` and
    ``check_env`` require it), so the environment returns the team reward as the scalar and the vector
    of per-agent rewards in ``info[agent_rewards_key]``. :meth:`add` reads it from the infos and
    :meth:`sample` returns it, sampled with the same indices as the rest of the transition, as
    ``agent_rewards`` of shape ``(batch_size, n_agents)``. The buffer pickles with everything else, so
    ``save_replay_buffer`` / ``load_replay_buffer`` keep the per-agent rewards. A buffer that is not full
    pickles only its filled rows (a checkpoint after 100 steps is small whatever ``buffer_size``) and is
    unpickled at its full capacity again; :meth:`with_capacity` moves it into a buffer of another size.

    :param buffer_size: Max number of transitions in the buffer.
    :param observation_space: Observation space.
    :param action_space: Action space.
    :param device: PyTorch device of the sampled tensors.
    :param n_envs: Number of parallel environments.
    :param optimize_memory_usage: See :class:`~stable_baselines3.common.buffers.ReplayBuffer`.
    :param handle_timeout_termination: See :class:`~stable_baselines3.common.buffers.ReplayBuffer`.
    :param n_agents: Number of agents (length of ``info[agent_rewards_key]``). The algorithms of this
        package fill it in from their agent layout.
    :param agent_rewards_key: Key of the per-agent reward vector in the step ``info`` dictionaries.
    :param broadcast_missing_rewards: When an ``info`` has no per-agent rewards, give every agent the
        scalar (team) reward instead of raising. Always done for a single agent.
    """

    agent_rewards: np.ndarray

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        n_agents: int | None = None,
        agent_rewards_key: str = "agent_rewards",
        broadcast_missing_rewards: bool = False,
    ):
        if (
            n_agents is None
            or isinstance(n_agents, bool)
            or not isinstance(n_agents, (int, np.integer))
            or n_agents < 1
        ):
            raise ValueError(f"MultiAgentReplayBuffer needs `n_agents` >= 1, got {n_agents!r}.")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.n_agents = int(n_agents)
        self.agent_rewards_key = agent_rewards_key
        self.broadcast_missing_rewards = broadcast_missing_rewards
        self.agent_rewards = np.zeros((self.buffer_size, self.n_envs, self.n_agents), dtype=np.float32)

    def _ring_arrays(self) -> list[str]:
        """Names of the arrays with one row per slot of the ring (observations, actions, rewards, ...)."""
        return [
            name
            for name, value in vars(self).items()
            if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == self.buffer_size
        ]

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        if self.full:
            return state
        rows = {name: self.pos for name in self._ring_arrays()}
        if self.optimize_memory_usage and "observations" in rows:  # next observation of the last transition
            rows["observations"] = min(self.pos + 1, self.buffer_size)
        for name, count in rows.items():
            state[name] = state[name][:count]
        state["_rows_at_fill"] = sorted(rows)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        capacity = int(state["buffer_size"])
        for name in state.pop("_rows_at_fill", []):
            rows = state[name]
            full = np.zeros((capacity, *rows.shape[1:]), dtype=rows.dtype)
            full[: len(rows)] = rows
            state[name] = full
        self.__dict__.update(state)

    def with_capacity(self, capacity: int) -> MultiAgentReplayBuffer:
        """This buffer's transitions (oldest first) in a buffer of ``capacity`` transitions; ``self`` when
        the capacity is already ``capacity``.

        :raises ValueError: when the transitions do not fit, or with ``optimize_memory_usage``.
        """
        if capacity == self.buffer_size:
            return self
        count = self.size()
        if count > capacity:
            raise ValueError(f"the replay buffer holds {count} transitions, more than buffer_size={capacity}")
        if self.optimize_memory_usage:
            raise ValueError("a replay buffer with optimize_memory_usage=True cannot change its buffer_size")
        order = np.r_[self.pos : self.buffer_size, 0 : self.pos] if self.full else np.arange(count)
        state = self.__dict__.copy()
        names = self._ring_arrays()
        for name in names:
            state[name] = state[name][order]
        state.update(buffer_size=capacity, pos=count % capacity, full=count == capacity, _rows_at_fill=names)
        resized = object.__new__(type(self))
        resized.__setstate__(state)
        return resized

    def _agent_rewards_from_infos(self, reward: np.ndarray, infos: list[dict[str, Any]]) -> np.ndarray:
        rewards = np.empty((self.n_envs, self.n_agents), dtype=np.float32)
        scalar = np.asarray(reward, dtype=np.float32).reshape(self.n_envs)
        if len(infos) != self.n_envs:
            raise ValueError(f"Expected {self.n_envs} info dicts (one per env), got {len(infos)}.")
        for env_idx, info in enumerate(infos):
            value = info.get(self.agent_rewards_key)
            if value is None:
                if self.n_agents == 1 or self.broadcast_missing_rewards:
                    rewards[env_idx] = scalar[env_idx]
                    continue
                raise KeyError(
                    f"MultiAgentReplayBuffer: the step info of env {env_idx} has no {self.agent_rewards_key!r} "
                    f"entry; the environment must return the {self.n_agents} per-agent rewards there "
                    "(or pass replay_buffer_kwargs=dict(broadcast_missing_rewards=True) to use the team reward)."
                )
            value = np.asarray(value, dtype=np.float32).reshape(-1)
            if value.shape != (self.n_agents,):
                raise ValueError(
                    f"info[{self.agent_rewards_key!r}] of env {env_idx} has shape {value.shape}, "
                    f"expected ({self.n_agents},)."
                )
            rewards[env_idx] = value
        if not np.all(np.isfinite(rewards)):
            raise ValueError(f"Non-finite per-agent rewards reached the replay buffer: {rewards}.")
        return rewards

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one transition per env; the per-agent rewards are read from ``infos``."""
        # Written before ``super().add()``, which advances ``self.pos``.
        self.agent_rewards[self.pos] = self._agent_rewards_from_infos(reward, infos)
        super().add(obs, next_obs, action, reward, done, infos)

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> MultiAgentReplayBufferSamples:
        if self.n_envs == 1:
            samples = super()._get_samples(batch_inds, env=env)
            env_indices = np.zeros(len(batch_inds), dtype=np.int64)
        else:
            # The parent draws the env of each sample from NumPy's global generator; replay that draw
            # (same state, same call) to pick the per-agent rewards of the same transitions, then
            # leave the generator where the parent left it.
            state = np.random.get_state()
            samples = super()._get_samples(batch_inds, env=env)
            state_after = np.random.get_state()
            np.random.set_state(state)
            env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
            np.random.set_state(state_after)
        agent_rewards = self._normalize_reward(self.agent_rewards[batch_inds, env_indices], env)
        return MultiAgentReplayBufferSamples(*samples, agent_rewards=self.to_torch(agent_rewards))
