"""A small, fast environment with the ``StarRisUvaa-v0`` contract, for the algorithm tests.

UAVs fly in a 100 m x 100 m x 30 m box; UAV ``m`` is rewarded for being close (horizontally) to
its user (user K for even ``m``, user J for odd ``m``) and pays a small speed-dependent energy cost
that is lowest at the maximum-endurance speed. Everything the algorithms read from the real
environment is here: the global state layout, the agent-major joint action with the same affine
speed map, ``info["agent_rewards"]`` and the attributes ``n_agents``, ``agent_action_dim``,
``observation_layout`` and ``velocity_guidance``.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

V_MIN, V_MAX, V_ME = 0.0, 20.0, 10.21
AREA = np.array([100.0, 100.0, 30.0])


class ToyUavEnv(gym.Env):
    """
    :param n_uavs: Number of UAVs (agents).
    :param horizon: Episode length; episodes end by truncation.
    :param energy_weight: Weight of the energy term of each UAV's reward.
    :param expose_attributes: Whether to expose the contract's attributes (``False`` tests the
        algorithms' error messages).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, n_uavs: int = 2, horizon: int = 20, energy_weight: float = 0.1, expose_attributes: bool = True):
        super().__init__()
        self.n_uavs = n_uavs
        self.horizon = horizon
        self.energy_weight = energy_weight
        self.observation_space = spaces.Box(-1.0, 1.0, (3 * n_uavs + 4,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (4 * n_uavs,), np.float32)
        if expose_attributes:
            self.n_agents = n_uavs
            self.agent_action_dim = 4
            self.observation_layout = {"per_agent": 3, "shared": 4}
            self.velocity_guidance = {"action_index": 1, "v_min": V_MIN, "v_max": V_MAX, "v_me": V_ME, "sigma": 1.0}
        self._uavs = np.zeros((n_uavs, 3))
        self._users = np.zeros((2, 2))
        self._t = 0
        #: Speeds (m/s) flown in the latest step, for tests.
        self.last_speeds = np.zeros(n_uavs)

    def _obs(self) -> np.ndarray:
        uavs = 2.0 * self._uavs / AREA - 1.0
        users = 2.0 * self._users / AREA[:2] - 1.0
        return np.concatenate([uavs.reshape(-1), users.reshape(-1)]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._uavs = self.np_random.uniform(0.0, 1.0, (self.n_uavs, 3)) * AREA
        self._users = self.np_random.uniform(0.1, 0.9, (2, 2)) * AREA[:2]
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        blocks = np.clip(np.asarray(action, dtype=np.float64).reshape(self.n_uavs, 4), -1.0, 1.0)
        speed = V_MIN + (blocks[:, 1] + 1.0) / 2.0 * (V_MAX - V_MIN)
        heading = np.pi * blocks[:, 2]
        climb = 2.0 * blocks[:, 3]
        self._uavs[:, 0] += speed * np.cos(heading)
        self._uavs[:, 1] += speed * np.sin(heading)
        self._uavs[:, 2] += climb
        self._uavs = np.clip(self._uavs, 0.0, AREA)
        self.last_speeds = speed
        targets = self._users[np.arange(self.n_uavs) % 2]
        distance = np.linalg.norm(self._uavs[:, :2] - targets, axis=1) / AREA[0]
        energy = ((speed - V_ME) / V_MAX) ** 2
        agent_rewards = -distance - self.energy_weight * energy
        self._t += 1
        info = {"agent_rewards": agent_rewards.astype(np.float64)}
        return self._obs(), float(agent_rewards.mean()), False, self._t >= self.horizon, info


def make_toy_env(**kwargs: Any) -> ToyUavEnv:
    """Factory for ``make_vec_env`` / ``SubprocVecEnv``."""
    return ToyUavEnv(**kwargs)


#: Small networks and batches that keep the algorithm tests fast.
SMALL: dict[str, Any] = {
    "learning_starts": 16,
    "batch_size": 16,
    "buffer_size": 1_000,
    "policy_kwargs": {"net_arch": [16, 16]},
}


def toy_learner(cls: type, slots: int, **kwargs: Any) -> Any:
    """A learner on the 3-UAV toy env (hidden [16, 16], batch 32, 32 random warm-up slots, lr 1e-3, seed 3)
    after ``learn(slots)``."""
    model = cls(
        "MlpPolicy",
        make_toy_env(n_uavs=3),
        learning_starts=32,
        batch_size=32,
        policy_kwargs=dict(net_arch=[16, 16]),
        learning_rate=1e-3,
        buffer_size=1000,
        seed=3,
        **kwargs,
    )
    model.learn(slots)
    return model


def single_thread() -> Iterator[None]:
    """Run a test with one torch thread (tiny networks; ``pytest -n 2`` already uses both cores)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)
