"""Two oracle bounds: per-slot searches over excitation weights and moves, scored on copies of the env.

Neither is fast or learnable; they say how far a policy of the centralised env could go. Each slot,
:class:`SlotOracle` scores candidate joint actions by the team reward of eq. 21 (the mean of the per-UAV
rewards) summed over ``horizon`` slots (the first slot flies the candidate, the rest the base policy), on
deep copies of the env's simulator (constants shared, state copied):

- ``kind="full"`` (full knowledge): one copy that keeps the env's generator state, so a candidate is scored on
  the slot's true channels, the users' true next positions and the STAR-RIS agent's own draws; with
  ``horizon=1`` the score of the chosen action is the reward the env then pays.
- ``kind="causal"`` (its causal twin): the expected score over ``draws`` copies whose generators are reseeded
  from the oracle's own generator and whose users' hidden motion state (speed, heading) is replaced by a draw
  from the Gauss-Markov model given the last two observed user positions; what a copy still shares with the
  env is what the observation history holds (positions, the UAVs' own last moves) and the STAR-RIS agent's
  memory of its own earlier configurations. All candidates of a slot are scored on the same draws.

Candidates: the moves of the base :class:`~star_ris_uvaa.scripted_family.FormationPolicy` toward its line
formation for the users' predicted positions, for their observed positions, for (``full`` only) their true
next positions, and, once the formation has formed, hovering in place, each at full excitation; then, for
the best move, coordinate ascent over :data:`EXCITATION_GRID` per UAV (``passes`` sweeps over the UAVs,
starting from full excitation and accepting only a strict improvement), so the chosen excitation never
scores below full excitation. ``moves`` keeps a subset of the candidate moves (with ``passes=0`` and
``moves=("formation_predicted",)`` the oracle flies its base policy's own action at full excitation), so the
bound can be split into what the choice of move and what the excitation search add.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .actions import normalised_to_physical, physical_to_normalised
from .core import UvaaSimulator
from .physics.mobility import UserMotionState
from .scripted_family import FormationMemory, FormationPolicy

__all__ = ["EXCITATION_GRID", "MOVES", "ORACLE_KINDS", "SlotOracle", "SlotSearch", "simulator_copy"]

#: The oracles' kinds (see the module docstring).
ORACLE_KINDS = ("full", "causal")
#: The excitation weights the coordinate ascent tries per UAV (the probe's grid).
EXCITATION_GRID = (0.0, 0.25, 0.5, 0.75, 1.0)
#: The candidate moves (see the module docstring); ``formation_true_users`` is the full-knowledge oracle's only.
MOVES = ("formation_predicted", "formation_observed", "formation_true_users", "hover")


def simulator_copy(simulator: UvaaSimulator) -> UvaaSimulator:
    """A deep copy of a simulator's state (positions, users, generator, STAR-RIS agent) sharing its constants."""
    memo: dict[int, Any] = {id(simulator.config): simulator.config, id(simulator.scenario): simulator.scenario}
    memo[id(simulator.mobility)] = simulator.mobility
    if simulator._fast is not None:
        memo[id(simulator._fast)] = simulator._fast
    return copy.deepcopy(simulator, memo)


@dataclass
class SlotSearch:
    """What one slot's search found (kept as :attr:`SlotOracle.last_search`).

    :ivar move: name of the chosen move.
    :ivar full_excitation: the chosen move's score at full excitation (team reward summed over the horizon).
    :ivar score: the score of the chosen action (``>= full_excitation``).
    :ivar excitation: the chosen excitation weights ``(N,)``.
    :ivar evaluations: candidate actions scored.
    :ivar move_scores: every move's score at full excitation.
    """

    move: str
    full_excitation: float
    score: float
    excitation: np.ndarray
    evaluations: int
    move_scores: dict[str, float] = field(default_factory=dict)


class SlotOracle:
    """A per-slot search over moves and excitation weights (see the module docstring).

    :param env: the centralised env it acts in (``StarRisUvaaEnv`` or a wrapper of one); its simulator is read,
        never stepped.
    :param base: the formation policy whose moves are the candidates (and that flies slots after the first).
    :param kind: one of :data:`ORACLE_KINDS`.
    :param grid: excitation weights tried per UAV.
    :param passes: coordinate-ascent sweeps over the UAVs.
    :param draws: fresh channel draws per candidate (``causal`` only).
    :param horizon: slots a candidate is scored over (>= 1).
    :param seed: seed of the causal oracle's own generator (with the episode's seed, :meth:`reset`).
    :param moves: the candidate moves kept (a subset of :data:`MOVES` holding a ``formation_*`` move, since
        ``hover`` is offered only once the formation has formed); ``None``: every move of ``kind``.
    """

    def __init__(
        self,
        env: Any,
        base: FormationPolicy,
        kind: str = "full",
        grid: tuple[float, ...] = EXCITATION_GRID,
        passes: int = 2,
        draws: int = 3,
        horizon: int = 1,
        seed: int = 0,
        moves: tuple[str, ...] | None = None,
    ) -> None:
        if kind not in ORACLE_KINDS:
            raise ValueError(f"oracle kind must be one of {list(ORACLE_KINDS)}, got {kind!r}")
        offered = MOVES if kind == "full" else tuple(m for m in MOVES if m != "formation_true_users")
        if moves is not None and (
            not moves or set(moves) - set(offered) or not any(m.startswith("formation_") for m in moves)
        ):
            raise ValueError(
                f"moves must be a subset of {list(offered)} (the {kind} oracle's) holding a formation_* move, "
                f"got {moves!r}"
            )
        if passes < 0 or draws < 1 or horizon < 1:
            raise ValueError(f"passes must be >= 0, draws and horizon >= 1; got {passes}, {draws} and {horizon}")
        if not grid or min(grid) < 0.0 or max(grid) > 1.0:
            raise ValueError(f"grid must hold excitation weights in [0, 1], got {grid!r}")
        self.env = getattr(env, "unwrapped", env)
        self.base, self.kind, self.grid = base, kind, tuple(float(g) for g in grid)
        self.passes, self.draws, self.horizon, self.seed = passes, draws, horizon, seed
        self.moves = offered if moves is None else tuple(moves)
        self.config = self.env.config
        self._rng = np.random.default_rng(seed)
        self.last_search: SlotSearch | None = None

    def reset(self, episode_seed: int | None = None) -> None:
        """Start an episode: forget the base policy's memory and reseed the oracle's own generator."""
        self.base._memory.clear()
        self._rng = np.random.default_rng([self.seed, -1 if episode_seed is None else episode_seed])

    def _templates(self, users: np.ndarray, moved: np.ndarray) -> list[UvaaSimulator]:
        """The copies a slot's candidates are scored on (each candidate steps fresh copies of these).

        :param users: the users' observed ground positions ``(2, 2)`` (m).
        :param moved: their displacement since the last observation ``(2, 2)`` (m; zero at an episode's start).
        """
        simulator = self.env.parallel_env.simulator
        if self.kind == "full":
            return [simulator_copy(simulator)]
        config = self.config
        a, noise = config.user_memory, np.sqrt(1.0 - config.user_memory**2)
        observed = np.linalg.norm(moved, axis=1) > 0.0
        templates = []
        for _ in range(self.draws):
            copied = simulator_copy(simulator)
            copied.rng = np.random.default_rng(self._rng.integers(2**63))
            speed = np.where(observed, np.linalg.norm(moved, axis=1) / config.slot_s, config.user_mean_speed_mps)
            heading = np.where(observed, np.arctan2(moved[:, 1], moved[:, 0]), self._rng.uniform(-np.pi, np.pi, 2))
            draw = self._rng.standard_normal((2, 2)) * noise
            speed = np.maximum(
                a * speed + (1 - a) * config.user_mean_speed_mps + config.user_speed_std_mps * draw[0], 0
            )
            heading = heading + config.user_direction_std_rad * draw[1]
            copied.users = UserMotionState(users.copy(), speed, heading, heading.copy())
            copied._packed_users = None
            templates.append(copied)
        return templates

    def _score(self, templates: list[UvaaSimulator], action: np.ndarray, memory: FormationMemory) -> float:
        """Mean over the templates of the team reward of ``action`` then ``horizon - 1`` base-policy slots."""
        total = 0.0
        for template in templates:
            copied = simulator_copy(template)
            result = copied.step(normalised_to_physical(action.reshape(-1, 4), self.config))
            total += float(result.agent_rewards.mean())
            base = copy.deepcopy(self.base) if self.horizon > 1 else self.base
            if self.horizon > 1:
                base._memory[0] = copy.deepcopy(memory)
            for _ in range(self.horizon - 1):
                if result.truncated:
                    break
                follow = base.predict(result.observation)[0]
                result = copied.step(normalised_to_physical(follow.reshape(-1, 4), self.config))
                total += float(result.agent_rewards.mean())
        return total / len(templates)

    def _moves(
        self, observation: np.ndarray
    ) -> tuple[dict[str, tuple[np.ndarray, FormationMemory]], np.ndarray, np.ndarray]:
        """The candidate moves (physical actions ``(N, 4)`` at full excitation, with the memory each leaves), the
        users' observed positions ``(2, 2)`` and their displacement since the last observation ``(2, 2)`` (m)."""
        prior = self.base._memory.get(0)
        before = None if prior is None else prior.users.copy()
        positions, predicted, memory = self.base.begin_slot(observation, 0, False)
        observed = memory.users.copy()
        moved = np.zeros((2, 2)) if before is None or memory is not prior else observed - before
        hypotheses = {"formation_predicted": predicted, "formation_observed": observed}
        if "formation_true_users" in self.moves:
            peek = simulator_copy(self.env.parallel_env.simulator)
            hover = np.zeros((self.config.n_uavs, 4))
            hypotheses["formation_true_users"] = peek.step(hover).info["user_positions"]
        moves = {}
        for name, users in hypotheses.items():
            if name not in self.moves:
                continue
            after = copy.deepcopy(memory)
            moves[name] = (self.base.formation_actions(positions, users, after), after)
        # offered before the formation has formed, a greedy slot-by-slot score would keep the swarm from forming
        if memory.formed and "hover" in self.moves:
            hover = np.zeros((self.config.n_uavs, 4))
            hover[:, 1] = self.config.min_horizontal_speed_mps
            moves["hover"] = (hover, copy.deepcopy(memory))
        for physical, _ in moves.values():
            physical[:, 0] = 1.0
        return moves, observed, moved

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The chosen joint normalised action ``(4 N,)`` (float32) for the env's current observation."""
        moves, users, moved = self._moves(np.asarray(observation, dtype=float))
        templates = self._templates(users, moved)
        scores: dict[str, float] = {}
        actions: dict[str, np.ndarray] = {}
        for name, (physical, after) in moves.items():
            actions[name] = physical_to_normalised(physical, self.config).reshape(-1).astype(np.float32)
            scores[name] = self._score(templates, actions[name], after)
        move = max(scores, key=scores.__getitem__)
        best_action, best, memory = actions[move].copy(), scores[move], moves[move][1]
        levels = physical_to_normalised(np.column_stack([self.grid, np.zeros((len(self.grid), 3))]), self.config)[:, 0]
        evaluations = len(scores)
        for _ in range(self.passes):
            improved = False
            for uav in range(self.config.n_uavs):
                for level in levels:
                    if np.float32(level) == best_action[4 * uav]:
                        continue
                    candidate = best_action.copy()
                    candidate[4 * uav] = level
                    score = self._score(templates, candidate, memory)
                    evaluations += 1
                    if score > best:
                        best_action, best, improved = candidate, score, True
            if not improved:
                break
        self.base._memory[0] = memory
        excitation = normalised_to_physical(best_action.reshape(-1, 4), self.config)[:, 0]
        self.last_search = SlotSearch(move, scores[move], best, excitation, evaluations, scores)
        return best_action
