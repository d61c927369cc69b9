"""The centralised Gymnasium view: one joint action for the whole swarm, one scalar reward.

## Action Space
``Box(-1, 1, (4 N,), float32)``, agent-major: UAV ``m`` owns ``[4m : 4m + 4]`` = (``I_m``, horizontal
speed, heading, vertical speed), each mapped affinely from ``[-1, 1]`` onto the per-UAV bounds of eq. 19
(:func:`~star_ris_uvaa.actions.physical_action_bounds`, e.g. ``v = v_min + (a + 1) / 2 (v_max - v_min)``)
with ``horizontal_action="polar"``; with ``"cartesian"`` (the default) the middle two are ``(v_x, v_y) / v_max``
instead (:mod:`star_ris_uvaa.actions`). With ``residual_base`` naming a scripted policy the block is a
normalised residual ``(dI, dx, dy, dz)`` on that policy's action of the slot (:mod:`star_ris_uvaa.residual`).
The PettingZoo views with ``normalised_actions=True`` take each UAV's block of this action.

## Observation Space
The normalised global state of eq. 18, ``Box(-1, 1, (3 N + 4,), float32)``:
``[uav_0 x, y, z, ..., uav_{N-1} x, y, z, user_K x, y, user_J x, y]``.

## Rewards
The scalar reward is the **team reward**: the mean of the per-UAV rewards of eq. 21, which are
returned in ``info["agent_rewards"]`` (shape ``(N,)``) for multi-agent learners.

## Info
Every step: ``rate_bps``, ``rate_k_bps``, ``rate_j_bps`` (bit/s), ``energy_j`` (``(N,)``, J of the slot),
``agent_rewards``, ``reward_terms`` (dict of ``(N,)`` arrays that sum to ``agent_rewards``),
``collisions`` (``(N,)`` number of UAVs closer than ``D_min``), ``out_of_bounds`` (``(N,)`` bool: a move
clipped to the box), ``separation_held`` (``(N,)`` bool: a move refused by ``separation_constraint="hold"``),
``qos_met``, ``ris_objective``, ``ris_reflection_split_mean``, ``constraints`` (eq. 17 checks),
``uav_positions``, ``user_positions``, ``slot``; with ``difference_rewards=True`` also
``difference_rewards`` (``(N,)``: each UAV's eq. 21 reward with its own share of the sum rate as the rate term).

## Learner-facing attributes
``n_agents``, ``agent_action_dim`` (4), ``observation_layout`` (``{"per_agent": 3, "shared": 4}``; 7 per agent
with ``observe_phases``),
``velocity_guidance`` (horizontal speed index, bounds, ``v_me`` and ``sigma_b`` for eq. 29).

## Rendering
``render_mode="rgb_array"``: ``render()`` returns a frame of the scene (:mod:`star_ris_uvaa.render`), so
Gymnasium's ``RecordVideo`` and rl_zoo3's ``record_video`` work; ``"human"``: a window updated by ``reset``
and ``step``.

## Recording episodes
``record_episodes=FOLDER`` (a constructor keyword, like ``render_mode``, not a ScenarioConfig field) saves
every finished episode with :class:`~star_ris_uvaa.episode.EpisodeRecorder` as
``FOLDER/episode_<index>.npz`` (the first free index, reserved atomically, so that several envs or
processes can share a folder); ``python -m star_ris_uvaa.view FILE`` turns a file into the HTML viewer.
``gym.make("StarRisUvaa-v0", record_episodes="episodes")`` or rl_zoo3's
``--env-kwargs record_episodes:"'episodes'"`` (``python -m sb3_hmcd.enjoy``) record what they run.
``recorded_episodes`` lists the files written.

## Episode End
An episode is ``horizon`` slots (a ScenarioConfig field, default 100) and the env truncates it itself:
``spec.max_episode_steps`` is None, ``gym.make("StarRisUvaa-v0", horizon=200)`` plays 200 slots, and
``gym.make(..., max_episode_steps=K)`` is refused unless ``K == horizon`` (:mod:`star_ris_uvaa.registration`).

## Version History
- v0 (star-ris-uvaa 0.1.0, the first release): the dynamics of this release, whose defaults are the
  geofence (``area_constraint="geofence"``), the separation hold (``separation_constraint="hold"``) and
  Cartesian horizontal actions (``horizontal_action="cartesian"``); the paper's literal variants are
  ScenarioConfig fields. Changes before 0.1.0 were not released and keep v0. From 0.1.0 on, a change of
  the default dynamics, observations, actions or rewards gets a new id (``StarRisUvaa-v1``).

Everything else (physics, starting state, arguments) is as in :mod:`star_ris_uvaa.parallel_env`; any
:class:`~star_ris_uvaa.config.ScenarioConfig` field is a keyword.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from .actions import normalised_to_physical
from .config import ScenarioConfig
from .episode import EpisodeRecorder
from .parallel_env import StarRisUvaaParallelEnv
from .render import RENDER_FPS, RENDER_MODES, SceneRendering, SceneView, check_render_mode
from .residual import ResidualFrame
from .validation import checked_seed, real_array


class StarRisUvaaEnv(SceneRendering, gymnasium.Env[np.ndarray, np.ndarray]):
    """Centralised Gymnasium env over :class:`StarRisUvaaParallelEnv` (registered as ``StarRisUvaa-v0``)."""

    metadata = {"name": "StarRisUvaa-v0", "render_modes": list(RENDER_MODES), "render_fps": RENDER_FPS}  # noqa: RUF012 (an instance attribute in gymnasium)
    agent_action_dim = 4

    def __init__(
        self,
        config: ScenarioConfig | None = None,
        render_mode: str | None = None,
        record_episodes: str | Path | None = None,
        **overrides: Any,
    ) -> None:
        self.render_mode = check_render_mode(render_mode)
        # Through ScenarioConfig.replace, so that a keyword of the PettingZoo view alone (normalised_actions) is
        # refused as an unknown field rather than handed on to it.
        self.parallel_env = StarRisUvaaParallelEnv((config or ScenarioConfig()).replace(**overrides))
        self.config = self.parallel_env.config
        self._simulator = self.parallel_env.simulator
        n = self.config.n_uavs
        self.n_agents = n
        self.observation_layout = {"per_agent": 7 if self.config.observe_phases else 3, "shared": 4}
        self.observation_space = self.parallel_env.observation_space("uav_0")
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (self.agent_action_dim * n,), dtype=np.float32)
        self._scene = SceneView(self.config, self._simulator, render_mode) if render_mode else None
        self._residual = ResidualFrame(self.config) if self.config.residual_base != "none" else None
        self.record_episodes = None if record_episodes is None else Path(record_episodes)
        self.recorded_episodes: list[Path] = []
        self._recorder: EpisodeRecorder | None = None
        self._record_seed: int | None = None
        self._record_index = 0
        if self.record_episodes is not None:
            self._recorder = EpisodeRecorder(self.config, label="recorded by StarRisUvaaEnv(record_episodes=...)")

    @property
    def velocity_guidance(self) -> dict[str, float | int | str] | None:
        """Horizontal speed index, bounds and ``v_me`` for the adaptive velocity transition (eq. 29); None in a
        residual frame (``residual_base``), whose actions hold no speed to guide."""
        return None if self._residual is not None else self._simulator.velocity_guidance

    def to_physical(self, action: np.ndarray) -> np.ndarray:
        """Joint ``[-1, 1]`` action ``(4 N,)`` to physical per-UAV actions ``(N, 4)`` (clipped first; the frame of
        ``horizontal_action``, see :mod:`star_ris_uvaa.actions`; in a residual frame the residual on the base
        policy's actions of the coming slot, :mod:`star_ris_uvaa.residual`)."""
        per_uav = np.asarray(action, dtype=float).reshape(self.n_agents, self.agent_action_dim)
        if self._residual is not None:
            return self._residual.normalised_to_physical(per_uav)
        return normalised_to_physical(per_uav, self.config)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        seed = checked_seed(seed)  # numpy integers too, which Gymnasium's own seeding refuses
        super().reset(seed=seed)
        observation = self._simulator.reset(seed)
        self.parallel_env.agents = list(self.parallel_env.possible_agents)
        if self._scene is not None:
            self._scene.after_reset()
        info = self._simulator.reset_info()
        if self._residual is not None:
            self._residual.observe(observation, episode_start=True)
        if self._recorder is not None:
            self._recorder.reset(info)
            self._record_seed = seed
        return observation, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = real_array(action, "action")
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {action.shape}")
        if not np.all(np.isfinite(action)):
            bad = sorted({int(i) // self.agent_action_dim for i in np.flatnonzero(~np.isfinite(action))})
            raise ValueError(f"action entries of UAV(s) {bad} are NaN or infinite; actions must be finite")
        physical = self.to_physical(action)
        result = self._simulator.step(physical)
        if self._residual is not None:
            self._residual.observe(result.observation, episode_start=False)
        if self._scene is not None:
            self._scene.after_step(result.info, physical)
        if self._recorder is not None:
            self._recorder.step(result.info, physical[:, 0])
            if result.truncated and self.record_episodes is not None:
                path = self._free_episode_path(self.record_episodes)
                self.recorded_episodes.append(self._recorder.save(path, seed=self._record_seed))
        return result.observation, float(result.agent_rewards.mean()), False, result.truncated, result.info

    def _free_episode_path(self, folder: Path) -> Path:
        """The first free ``folder/episode_<index>.npz``, reserved (another env may record to the same folder)."""
        folder.mkdir(parents=True, exist_ok=True)
        while True:
            path = folder / f"episode_{self._record_index:04d}.npz"
            self._record_index += 1
            try:
                path.touch(exist_ok=False)
            except FileExistsError:
                continue
            return path
