"""How a joint observation and a joint action split into agents.

The multi-agent algorithms of this package see one global state ``s`` (paper eq. 18) and one joint
action ``a = (a_0, ..., a_{N-1})`` (eq. 19), stored agent-major: agent ``m`` owns
``a[m * d : (m + 1) * d]`` with ``d = agent_action_dim``. The environment may describe itself
through attributes of its unwrapped instance (``n_agents``, ``agent_action_dim``,
``observation_layout``, and HMCD's ``velocity_guidance``); the algorithms take the same values as keywords and
fall back to the environment when a keyword is ``None``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

__all__ = [
    "AgentLayout",
    "get_env_attr",
    "resolve_agent_layout",
]


def get_env_attr(env: VecEnv | None, name: str) -> Any | None:
    """
    Read an attribute of the (unwrapped) environment through ``VecEnv.get_attr``.

    :param env: The vectorised environment, or ``None``.
    :param name: Attribute name.
    :return: The attribute of the first sub-environment, or ``None`` when there is no environment or
        it has no such attribute (``has_attr`` is used so that a ``SubprocVecEnv`` worker never raises).
    """
    if env is None or not env.has_attr(name):
        return None
    return env.get_attr(name, indices=[0])[0]


@dataclass(frozen=True)
class AgentLayout:
    """
    Sizes of the agents inside the joint observation and action vectors.

    :param n_agents: Number of agents ``N`` (UAVs).
    :param agent_action_dim: Size ``d`` of one agent's action block.
    :param obs_dim: Size of the global state vector.
    :param per_agent_obs: Size of each agent's own block at the start of the state
        (``s[p * m : p * (m + 1)]``), or ``None`` when the state has no such structure.
    :param shared_obs: Size of the shared tail of the state (``s[-c:]``), or ``None``.
    """

    n_agents: int
    agent_action_dim: int
    obs_dim: int
    per_agent_obs: int | None = None
    shared_obs: int | None = None

    @property
    def action_dim(self) -> int:
        """Size of the joint action."""
        return self.n_agents * self.agent_action_dim

    @property
    def has_observation_layout(self) -> bool:
        """Whether the state splits into per-agent blocks and a shared tail."""
        return self.per_agent_obs is not None and self.shared_obs is not None

    @property
    def local_obs_dim(self) -> int:
        """Size of one agent's local observation (own block followed by the shared tail)."""
        self._require_observation_layout()
        assert self.per_agent_obs is not None and self.shared_obs is not None
        return self.per_agent_obs + self.shared_obs

    def local_obs_indices(self) -> np.ndarray:
        """
        Indices of each agent's local observation in the global state.

        :return: Integer array of shape ``(n_agents, local_obs_dim)``; row ``m`` is
            ``[p m, ..., p m + p - 1, S - c, ..., S - 1]``.
        """
        self._require_observation_layout()
        assert self.per_agent_obs is not None and self.shared_obs is not None
        own = np.arange(self.n_agents)[:, None] * self.per_agent_obs + np.arange(self.per_agent_obs)[None, :]
        shared = np.broadcast_to(
            np.arange(self.obs_dim - self.shared_obs, self.obs_dim), (self.n_agents, self.shared_obs)
        )
        return np.concatenate([own, shared], axis=1).astype(np.int64)

    def observation_layout(self) -> dict[str, int] | None:
        """The layout as the environment's ``observation_layout`` dictionary (``None`` if unknown)."""
        if not self.has_observation_layout:
            return None
        assert self.per_agent_obs is not None and self.shared_obs is not None
        return {"per_agent": self.per_agent_obs, "shared": self.shared_obs}

    def _require_observation_layout(self) -> None:
        if not self.has_observation_layout:
            raise ValueError(
                "This model needs `observation_layout` = {'per_agent': p, 'shared': c} (each agent's local "
                "observation is its own block s[p*m : p*(m+1)] followed by the shared tail s[-c:]); pass it "
                "as a keyword or expose it as an attribute of the environment."
            )


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"`{name}` must be a positive integer, got {value!r}.")
    return int(value)


def resolve_agent_layout(
    observation_space: spaces.Space,
    action_space: spaces.Space,
    env: VecEnv | None = None,
    n_agents: int | None = None,
    agent_action_dim: int | None = None,
    observation_layout: Mapping[str, int] | None = None,
) -> AgentLayout:
    """
    Work out the agent layout from explicit keywords, falling back to the environment's attributes.

    Resolution order for each value: the keyword, then the attribute of the same name on the
    environment, then (for ``agent_action_dim``) ``action_dim / n_agents`` or the paper's 4.

    :param observation_space: The (flat ``Box``) global state space.
    :param action_space: The (flat ``Box``) joint action space, agent-major.
    :param env: Environment to read missing values from.
    :param n_agents: Number of agents, or ``None``.
    :param agent_action_dim: Size of one agent's action block, or ``None``.
    :param observation_layout: ``{"per_agent": p, "shared": c}`` or ``None``.
    :return: The validated layout.
    :raises ValueError: When the spaces are not flat boxes or the sizes do not add up.
    """
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
        raise ValueError(f"The observation space must be a flat Box (the global state), got {observation_space}.")
    if not isinstance(action_space, spaces.Box) or len(action_space.shape) != 1:
        raise ValueError(f"The action space must be a flat Box (the joint action), got {action_space}.")
    obs_dim = int(observation_space.shape[0])
    action_dim = int(action_space.shape[0])

    if n_agents is None:
        n_agents = get_env_attr(env, "n_agents")
    if agent_action_dim is None:
        agent_action_dim = get_env_attr(env, "agent_action_dim")
    if agent_action_dim is None:
        agent_action_dim = action_dim // int(n_agents) if n_agents else 4
    agent_action_dim = _positive_int(agent_action_dim, "agent_action_dim")
    if n_agents is None:
        if action_dim % agent_action_dim != 0:
            raise ValueError(
                f"The joint action dimension {action_dim} is not a multiple of `agent_action_dim`="
                f"{agent_action_dim}; pass `n_agents` and `agent_action_dim` explicitly."
            )
        n_agents = action_dim // agent_action_dim
    n_agents = _positive_int(n_agents, "n_agents")
    if n_agents * agent_action_dim != action_dim:
        raise ValueError(
            f"`n_agents`={n_agents} x `agent_action_dim`={agent_action_dim} = {n_agents * agent_action_dim} "
            f"does not match the joint action dimension {action_dim} (actions are agent-major)."
        )

    if observation_layout is None:
        observation_layout = get_env_attr(env, "observation_layout")
    per_agent = shared = None
    if observation_layout is not None:
        if not isinstance(observation_layout, Mapping) or set(observation_layout) != {"per_agent", "shared"}:
            raise ValueError(
                f"`observation_layout` must be a dict with keys 'per_agent' and 'shared', got {observation_layout!r}."
            )
        per_agent = _positive_int(observation_layout["per_agent"], "observation_layout['per_agent']")
        shared = int(observation_layout["shared"])
        if shared < 0:
            raise ValueError(f"`observation_layout['shared']` must be >= 0, got {shared}.")
        if per_agent * n_agents + shared != obs_dim:
            raise ValueError(
                f"`observation_layout`={dict(observation_layout)} gives {per_agent} x {n_agents} + {shared} = "
                f"{per_agent * n_agents + shared} state entries, but the observation space has {obs_dim}."
            )
    return AgentLayout(n_agents, agent_action_dim, obs_dim, per_agent, shared)
