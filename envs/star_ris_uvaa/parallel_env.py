"""The PettingZoo ``ParallelEnv`` of the STAR-RIS-assisted UVAA system (the UAV agents' MDP).

## Description
``N_M`` UAVs form a virtual antenna array (collaborative beamforming, eq. 3) and serve two mobile
ground users through a STAR-RIS: the same-side user K by reflection and the opposite-side user J by
transmission (energy splitting, eqs. 1-2). The STAR-RIS is a heterogeneous agent run inside every
step by a pluggable controller (``ris_controller``: ``atso`` (Algorithm 1, default), ``cophase``,
``random``, ``fixed``), so every learner and every evaluation sees the same STAR-RIS agent.

## Action Space
Per UAV ``uav_m``: ``Box([0, v_min, -pi, -w_max], [1, v_max, pi, w_max])`` = (excitation weight
``I_m``, horizontal speed (m/s), horizontal heading (rad, from +x), vertical speed (m/s)) of eq. 19.
Finite out-of-range values are clipped; NaN or infinite values raise ``ValueError``.

## Observation Space
Every UAV observes the global state of eq. 18, normalised to ``[-1, 1]``: the positions of all
UAVs (scaled to the flight box) then the (x, y) of user K and of user J (each scaled to its region).
Shape ``(3 N + 4,)``, float32.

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
Any field of :class:`star_ris_uvaa.config.ScenarioConfig` as a keyword, or ``config=``; and
``render_mode``: None (default), ``"rgb_array"`` (``render()`` returns a frame of the scene, see
:mod:`star_ris_uvaa.render`) or ``"human"`` (a window, updated by ``reset`` and ``step``).

## State
``state()`` is the global state of eq. 18 (every UAV observes it), in ``state_space``
(``Box(-1, 1, (3 N + 4,))``). ``star_ris_uvaa.env()`` / ``raw_env()`` give the AEC view.

## Version History
- v0: initial release.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from .config import ScenarioConfig
from .core import SlotResult, UvaaSimulator
from .render import RENDER_FPS, RENDER_MODES, SceneRendering, SceneView, check_render_mode
from .validation import real_array


class StarRisUvaaParallelEnv(SceneRendering, ParallelEnv):
    """PettingZoo parallel env; agents ``uav_0 .. uav_{N-1}``."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "star_ris_uvaa_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": RENDER_FPS,
        "is_parallelizable": True,
    }

    def __init__(self, config: ScenarioConfig | None = None, render_mode: str | None = None, **overrides: Any) -> None:
        self.render_mode = check_render_mode(render_mode)
        base = config or ScenarioConfig()
        self.config = base.replace(**overrides) if overrides else base
        self.simulator = UvaaSimulator(self.config)
        n = self.config.n_uavs
        self.possible_agents = [f"uav_{m}" for m in range(n)]
        self.agents: list[str] = []
        low, high = self.simulator.action_bounds
        self._action_space = gymnasium.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        size = self.simulator.observation_size
        self._observation_space = gymnasium.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.observation_spaces = {a: self._observation_space for a in self.possible_agents}
        self.action_spaces = {a: self._action_space for a in self.possible_agents}
        self.state_space = self._observation_space
        self._scene = SceneView(self.config, self.simulator, render_mode) if render_mode else None

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        observation = self.simulator.reset(seed)
        self.agents = list(self.possible_agents)
        info = self.simulator.reset_info()
        if self._scene is not None:
            self._scene.after_reset()
        return {a: observation for a in self.agents}, {a: info for a in self.agents}

    def step(
        self, actions: dict[str, np.ndarray]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions missing for agents {missing}")
        joint = np.stack([real_array(actions[a], f"action of {a}").reshape(-1) for a in self.possible_agents])
        result: SlotResult = self.simulator.step(joint)
        if self._scene is not None:
            self._scene.after_step(result.info, joint)
        agents = self.agents
        rewards = {a: float(r) for a, r in zip(agents, result.agent_rewards)}
        truncations = {a: result.truncated for a in agents}
        terminations = {a: False for a in agents}
        observations = {a: result.observation for a in agents}
        infos = {a: result.info for a in agents}
        if result.truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The global state of eq. 18 (normalised), shape ``(3 N + 4,)``."""
        return self.simulator.observation()
