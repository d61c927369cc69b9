"""The PettingZoo ``ParallelEnv`` of the STAR-RIS-assisted UVAA system (the UAV agents' MDP).

## Description
``N_M`` UAVs form a virtual antenna array (collaborative beamforming, eq. 3) and serve two mobile
ground users through a STAR-RIS: the same-side user K by reflection and the opposite-side user J by
transmission (energy splitting, eqs. 1-2). The STAR-RIS is a heterogeneous agent run inside every
step by a pluggable controller (``ris_controller``: ``atso`` (Algorithm 1, default), ``cophase``,
``random``, ``fixed``), so every learner and every evaluation sees the same STAR-RIS agent.

## Action Space
Per UAV ``uav_m``, in the frame of ``horizontal_action`` (as in the centralised view,
:mod:`star_ris_uvaa.actions`), physical by default (``normalised_actions=False``):

- ``"cartesian"`` (the config default): ``Box([0, -v_max, -v_max, -w_max], [1, v_max, v_max, w_max])`` =
  (excitation weight ``I_m``, horizontal velocity ``(v_x, v_y)`` (m/s), vertical speed (m/s)); the UAV
  flies the speed ``|(v_x, v_y)|`` clipped to ``[v_min, v_max]`` in the heading ``atan2(v_y, v_x)``;
- ``"polar"``: ``Box([0, v_min, -pi, -w_max], [1, v_max, pi, w_max])`` = (``I_m``, horizontal speed (m/s),
  heading (rad, from +x), vertical speed (m/s)), eq. 19 as written.

With ``normalised_actions=True`` it is ``Box(-1, 1, (4,))``, the UAV's block of the centralised view's
joint action. Finite out-of-range values are clipped; NaN or infinite values raise ``ValueError``.
``step`` takes a dict with exactly one action of shape ``(4,)`` per live agent: a missing or unknown agent,
another shape, non-real numbers or a non-mapping raise an error naming the agent, and leave the state
untouched.

## Observation Space
Every UAV observes the global state of eq. 18, normalised to ``[-1, 1]``: the positions of all
UAVs (scaled to the flight box) then the (x, y) of user K and of user J (each scaled to its region).
Shape ``(3 N + 4,)``, float32. Every agent gets an array of its own (writing into one changes no
other) and an info dict of its own (with its own ``reward_terms`` and ``constraints`` dicts); the arrays
inside the info dicts are shared between the agents and read-only.

## Rewards
Per-UAV reward of eq. 21 (see :mod:`star_ris_uvaa.reward` for the normalisation and terms).

## Starting State
UAVs uniform in the flight box with pairwise separation at least ``D_min``, hovering; users
uniform in their regions at the mean speed; the STAR-RIS controller reset (ATSO: equal split and
random phases).

## Episode End
Truncation after ``horizon`` slots; there is no termination (UAVs leaving the area are clipped back
and penalised).

## Arguments
Any field of :class:`star_ris_uvaa.config.ScenarioConfig` as a keyword, or ``config=``;
``normalised_actions`` (default False: physical actions, see above); and ``render_mode``: None (default),
``"rgb_array"`` (``render()`` returns a frame of the scene, see :mod:`star_ris_uvaa.render`) or ``"human"``
(a window, updated by ``reset`` and ``step``).

## State
``state()`` is the global state of eq. 18 (every UAV observes it), in ``state_space``
(``Box(-1, 1, (3 N + 4,))``). ``star_ris_uvaa.env()`` / ``raw_env()`` give the AEC view.

## Version History
- v0: initial release.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, NoReturn

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from .actions import agent_action_bounds, agent_actions_to_physical
from .config import ScenarioConfig
from .core import SlotResult, UvaaSimulator
from .render import RENDER_FPS, RENDER_MODES, SceneRendering, SceneView, check_render_mode
from .residual import ResidualFrame
from .validation import real_array


class StarRisUvaaParallelEnv(SceneRendering, ParallelEnv):
    """PettingZoo parallel env; agents ``uav_0`` to ``uav_{N-1}``."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "star_ris_uvaa_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": RENDER_FPS,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config: ScenarioConfig | None = None,
        render_mode: str | None = None,
        normalised_actions: bool = False,
        **overrides: Any,
    ) -> None:
        if not isinstance(normalised_actions, (bool, np.bool_)):
            raise TypeError(f"normalised_actions must be True or False, got {normalised_actions!r}")
        self.render_mode = check_render_mode(render_mode)
        base = config or ScenarioConfig()
        self.config = base.replace(**overrides) if overrides else base
        self.normalised_actions = bool(normalised_actions)
        self.simulator = UvaaSimulator(self.config)
        n = self.config.n_uavs
        self.possible_agents = [f"uav_{m}" for m in range(n)]
        self.agents: list[str] = []
        self._agent_set = frozenset(self.possible_agents)
        low, high = agent_action_bounds(self.config, self.normalised_actions)
        self._action_space = gymnasium.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        size = self.simulator.observation_size
        self._observation_space = gymnasium.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.observation_spaces = {a: self._observation_space for a in self.possible_agents}
        self.action_spaces = {a: self._action_space for a in self.possible_agents}
        self.state_space = self._observation_space
        self._scene = SceneView(self.config, self.simulator, render_mode) if render_mode else None
        self._residual = ResidualFrame(self.config) if self.config.residual_base != "none" else None

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.action_spaces[agent]

    def to_physical(self, actions: np.ndarray) -> np.ndarray:
        """Per-agent actions of this view, shape ``(N, 4)`` in agent order (finite), to the physical
        ``(I, v, phi, omega)`` the UAVs fly, shape ``(N, 4)`` (:func:`~.actions.agent_actions_to_physical`; in a
        residual frame, :class:`~.residual.ResidualFrame` on the base policy's actions of the coming slot)."""
        if self._residual is None:
            return agent_actions_to_physical(actions, self.config, self.normalised_actions)
        if self.normalised_actions:
            return self._residual.normalised_to_physical(actions)
        return self._residual.physical(actions)

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        observation = self.simulator.reset(seed)
        self.agents = list(self.possible_agents)
        info = self.simulator.reset_info()
        if self._residual is not None:
            self._residual.observe(observation, episode_start=True)
        if self._scene is not None:
            self._scene.after_reset()
        return self._per_agent(observation, info)

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        physical = self.to_physical(self._joint_action(actions))
        result: SlotResult = self.simulator.step(physical)
        if self._residual is not None:
            self._residual.observe(result.observation, episode_start=False)
        if self._scene is not None:
            self._scene.after_step(result.info, physical)
        agents = self.agents
        rewards = dict(zip(agents, result.agent_rewards.tolist()))
        truncations = dict.fromkeys(agents, result.truncated)
        terminations = dict.fromkeys(agents, False)
        observations, infos = self._per_agent(result.observation, result.info)
        if result.truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _joint_action(self, actions: Any) -> np.ndarray:
        """The agents' actions as one float array ``(N, 4)`` in agent order, checked (see :meth:`_refuse`)."""
        if not isinstance(actions, Mapping) or actions.keys() != self._agent_set:
            self._refuse(actions)
        try:
            joint = np.asarray([actions[a] for a in self.possible_agents])
        except (TypeError, ValueError):  # ragged shapes
            self._refuse(actions)
        if joint.dtype.kind not in "iuf" or joint.shape != self.simulator.action_low.shape:
            self._refuse(actions)
        joint = joint.astype(float, copy=False)
        if not np.isfinite(joint).all():
            bad = np.flatnonzero(~np.isfinite(joint).all(axis=1)).tolist()
            raise ValueError(
                f"actions of UAV(s) {bad} contain NaN or infinite values (agents "
                f"{[self.possible_agents[m] for m in bad]}); actions must be finite"
            )
        return joint

    def _refuse(self, actions: Any) -> NoReturn:
        """Raise the error that names what is wrong with ``actions``: not a mapping (TypeError), missing or
        unknown agents, or an agent's action that is not real numbers of shape ``(4,)`` (ValueError)."""
        if not isinstance(actions, Mapping):
            raise TypeError(
                f"actions must be a dict mapping each agent of {self.agents} to its action, "
                f"got {type(actions).__name__}"
            )
        missing = [a for a in self.agents if a not in actions]
        unknown = sorted(map(repr, set(actions) - self._agent_set))
        if missing or unknown:
            problems = [f"actions missing for agents {missing}"] if missing else []
            problems += [f"actions given for unknown agents [{', '.join(unknown)}]"] if unknown else []
            raise ValueError(f"{'; '.join(problems)}; the agents are {self.agents}")
        shape = self._action_space.shape
        for agent in self.possible_agents:
            action = real_array(actions[agent], f"action of {agent}")
            if action.shape != shape:
                raise ValueError(f"action of {agent} must have shape {shape}, got shape {action.shape}")
        raise AssertionError("unreachable: the actions passed every check")

    def _per_agent(
        self, observation: np.ndarray, info: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Each agent's own observation array (a row of one copy) and own info dict (with its own nested dicts);
        the arrays in the info dicts, shared, are made read-only."""
        agents = self.agents
        nested = []
        for key, value in info.items():
            if type(value) is np.ndarray:
                value.setflags(write=False)
            elif type(value) is dict:
                nested.append(key)
                for item in value.values():
                    if type(item) is np.ndarray:
                        item.setflags(write=False)
        infos = {}
        for agent in agents:
            own = info.copy()
            for key in nested:
                own[key] = info[key].copy()
            infos[agent] = own
        return dict(zip(agents, np.repeat(observation[None], len(agents), axis=0))), infos

    def state(self) -> np.ndarray:
        """The global state of eq. 18 (normalised), shape ``(3 N + 4,)``."""
        return self.simulator.observation()
