"""A parametrised family of scripted policies that know the geometry and read the observation.

:class:`FormationPolicy` flies the swarm as a compact line formation and reads the observed user positions:

- **centre**: an anchor in the flight box (fractions of its extent per axis), pulled toward the users' ground
  positions by ``follow_k`` and ``follow_j``, kept inside the box by the formation's half-length; once the
  formation has formed, its centre follows that target at most ``centre_speed_mps``, optionally circling it
  (``orbit_speed_mps``, ``orbit_radius_m``: the UAVs then fly at about that speed, whose propulsion power is
  below the hover power of eq. 14);
- **shape and spread**: ``spacing_m`` between neighbours along the line's axis, which is ``"coherent"``
  (perpendicular to both ``u_K - u_S`` and ``u_J - u_S``, the differences of the unit vectors from the
  formation's centre to each user and to the STAR-RIS: with the array steered to the STAR-RIS (eq. 3), every
  element's phase toward both users is then the same, so the direct links get the full array gain as the
  STAR-RIS link does), ``"k_coherent"`` (horizontal, perpendicular to ``u_K - u_S`` only) or ``"fixed"``
  (along x, like ``toward_ris``);
- **users**: the users' positions after the slot are predicted from the last two observations by the
  Gauss-Markov mean (eq. of :mod:`~star_ris_uvaa.physics.mobility`), scaled by ``user_lead`` (0: the observed
  positions);
- **speed profile**: UAVs fly to their formation slots at most ``approach_speed_mps``;
- **separation**: with ``separation_yield`` (the default), a UAV whose move would end closer than
  ``min_separation_m`` to a lower-numbered UAV's move waits in place for the slot, so that the env's
  separation hold (which refuses both moves of such a pair) never holds two UAVs against each other slot
  after slot;
- **excitation**: a UAV whose array-factor phase toward the predicted user K is within
  ``arccos(excitation_threshold)`` of the array's resultant phase gets ``I_m = 1``, the others
  ``excitation_floor`` (``excitation_threshold = -1``: every UAV at full excitation).

:class:`BestScriptedPolicy` (``"best_scripted"``) is the family at the parameters found for the scenario by
``python -m experiments references search`` (on the tuning episodes), read from the package's
:data:`PARAMETERS_FILE`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .config import ScenarioConfig
from .physics.geometry import close_pairs
from .scripted_base import ScriptedPolicy

__all__ = [
    "PARAMETERS_FILE",
    "SHAPES",
    "BestScriptedPolicy",
    "FormationMemory",
    "FormationParameters",
    "FormationPolicy",
    "found_parameters",
    "scenario_key",
]

#: The line formation's axis rules (see the module docstring).
SHAPES = ("coherent", "k_coherent", "fixed")
#: The parameters of ``best_scripted`` per scenario (written by ``python -m experiments references search``).
PARAMETERS_FILE = Path(__file__).with_name("best_scripted.json")
#: The scenario fields that key :data:`PARAMETERS_FILE` (the fields the experiments sweep).
KEY_FIELDS = ("n_uavs", "ris_rows", "ris_cols", "direct_blockage_db")
#: A user that moved further than this between two observations (m) starts a new episode of that env.
EPISODE_JUMP_M = 5.0
#: Extra spacing over ``min_separation_m`` (m) that a formation always keeps, so that the hold never refuses it.
SEPARATION_SLACK_M = 0.02
#: Distance (m) from its slot within which a UAV counts as formed.
FORMED_M = 0.05


@dataclass(frozen=True)
class FormationParameters:
    """One member of the family (see the module docstring; ranges in ``FormationParameters.search_space``).

    :ivar shape: axis rule of the line, one of :data:`SHAPES`.
    :ivar spacing_m: distance between neighbouring UAVs (m); raised to ``min_separation_m`` plus
        :data:`SEPARATION_SLACK_M` where smaller.
    :ivar anchor_x: anchor of the centre as a fraction of the box's x extent (0: low face, 1: high face).
    :ivar anchor_y: the same along y (1: the face nearest the STAR-RIS in the default scenario).
    :ivar anchor_z: the same in altitude (0: lowest).
    :ivar follow_k: pull of the centre's ``(x, y)`` toward user K's ground position (0: none, 1: onto it).
    :ivar follow_j: the same toward user J.
    :ivar user_lead: scale of the predicted user displacement over the slot (0: the observed positions).
    :ivar approach_speed_mps: the UAVs' largest horizontal speed toward their slots (m/s).
    :ivar centre_speed_mps: the formed formation's largest centre speed toward its target (m/s).
    :ivar orbit_speed_mps: speed of the centre's circle around its target (m/s); 0: hold.
    :ivar orbit_radius_m: that circle's radius (m).
    :ivar excitation_threshold: cosine of the largest phase lag toward K at full excitation, in ``[-1, 1]``.
    :ivar excitation_floor: ``I_m`` of the UAVs beyond that lag, in ``[0, 1]``.
    :ivar separation_yield: let the higher-numbered UAV of a pair whose moves would end too close wait in place
        for the slot (True; it hovers, or flies toward its place at ``min_horizontal_speed_mps`` where that is above
        0), or fly both and leave the pair to the env's separation hold (False).
    """

    shape: str = "coherent"
    spacing_m: float = 0.55
    anchor_x: float = 0.5
    anchor_y: float = 0.95
    anchor_z: float = 0.0
    follow_k: float = 0.0
    follow_j: float = 0.0
    user_lead: float = 1.0
    approach_speed_mps: float = 20.0
    centre_speed_mps: float = 2.0
    orbit_speed_mps: float = 0.0
    orbit_radius_m: float = 2.0
    excitation_threshold: float = -1.0
    excitation_floor: float = 1.0
    separation_yield: bool = True

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"FormationParameters.shape must be one of {list(SHAPES)}, got {self.shape!r}")
        if not isinstance(self.separation_yield, bool):
            raise ValueError(f"FormationParameters.separation_yield must be a bool, got {self.separation_yield!r}")
        for name, (low, high) in self.search_space().items():
            value = getattr(self, name)
            if name != "shape" and not (isinstance(value, (int, float)) and low <= value <= high):
                raise ValueError(f"FormationParameters.{name} must be a number in [{low}, {high}], got {value!r}")

    @staticmethod
    def search_space() -> dict[str, tuple[Any, Any]]:
        """The range ``(low, high)`` of every numeric field (``shape``: its choices) that the search samples
        (``separation_yield`` is not searched)."""
        return {
            "shape": (SHAPES[0], SHAPES[-1]),
            "spacing_m": (0.0, 5.0),
            "anchor_x": (0.0, 1.0),
            "anchor_y": (0.0, 1.0),
            "anchor_z": (0.0, 1.0),
            "follow_k": (0.0, 1.0),
            "follow_j": (0.0, 1.0),
            "user_lead": (0.0, 2.0),
            "approach_speed_mps": (1.0, 100.0),
            "centre_speed_mps": (0.0, 20.0),
            "orbit_speed_mps": (0.0, 20.0),
            "orbit_radius_m": (0.5, 20.0),
            "excitation_threshold": (-1.0, 1.0),
            "excitation_floor": (0.0, 1.0),
        }

    @classmethod
    def from_dict(cls, values: dict[str, Any], source: str = "parameters") -> FormationParameters:
        """Parameters from a mapping (a JSON object), refusing unknown names and naming ``source``."""
        known = {spec.name for spec in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"{source}: unknown FormationParameters field(s) {unknown}; valid: {sorted(known)}")
        return cls(**values)


def _unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.maximum(np.linalg.norm(vectors, axis=-1, keepdims=True), 1e-12)


@dataclass
class FormationMemory:
    """What one env's policy remembers between slots (reset at each episode)."""

    users: np.ndarray
    centre: np.ndarray | None = None
    axis: np.ndarray | None = None
    orbit_phase: float = 0.0
    formed: bool = False


class FormationPolicy(ScriptedPolicy):
    """The line-formation family of the module docstring.

    :param config: the scenario.
    :param parameters: the family member; None: the defaults of :class:`FormationParameters`.
    """

    name = "formation"

    def __init__(self, config: ScenarioConfig, parameters: FormationParameters | None = None) -> None:
        super().__init__(config)
        self.parameters = parameters or FormationParameters()
        p, scn = self.parameters, self.scenario
        self.spacing = max(p.spacing_m, config.min_separation_m + SEPARATION_SLACK_M)
        self.offsets = (np.arange(self.n_uavs) - (self.n_uavs - 1) / 2) * self.spacing
        half_length = float(np.abs(self.offsets).max(initial=0.0)) + 0.5
        self.low, self.high = scn.area_low + half_length, scn.area_high - half_length
        middle = (scn.area_low + scn.area_high) / 2
        self.low, self.high = np.minimum(self.low, middle), np.maximum(self.high, middle)
        self.anchor = scn.area_low + np.array([p.anchor_x, p.anchor_y, p.anchor_z]) * (scn.area_high - scn.area_low)
        self._memory: dict[int, FormationMemory] = {}

    def predicted_users(self, users: np.ndarray, memory: FormationMemory) -> np.ndarray:
        """The users' ground positions after the slot, shape ``(2, 2)`` (m): the Gauss-Markov mean step from
        the last observed displacement, times ``user_lead``."""
        config = self.config
        moved = users - memory.users
        speed = np.linalg.norm(moved, axis=-1, keepdims=True) / config.slot_s
        mean_speed = config.user_memory * speed + (1.0 - config.user_memory) * config.user_mean_speed_mps
        return users + self.parameters.user_lead * mean_speed * config.slot_s * _unit(moved)

    def _centre(self, users: np.ndarray, memory: FormationMemory) -> np.ndarray:
        """The formation's centre after the slot (m), moving its memory on."""
        p = self.parameters
        target = self.anchor.copy()
        target[:2] += p.follow_k * (users[0] - target[:2]) + p.follow_j * (users[1] - target[:2])
        target = np.clip(target, self.low, self.high)
        if memory.centre is None or not memory.formed:
            memory.centre = target
        else:
            step = target - memory.centre
            distance = float(np.linalg.norm(step))
            limit = p.centre_speed_mps * self.config.slot_s
            memory.centre = target if distance <= limit else memory.centre + step * (limit / distance)
        centre = memory.centre
        if p.orbit_speed_mps > 0.0 and memory.formed:
            memory.orbit_phase += p.orbit_speed_mps * self.config.slot_s / p.orbit_radius_m
            circle = p.orbit_radius_m * np.array([math.cos(memory.orbit_phase), math.sin(memory.orbit_phase), 0.0])
            centre = np.clip(centre + circle, self.low, self.high)
        return centre

    def line_axis(self, centre: np.ndarray, users: np.ndarray) -> np.ndarray:
        """Unit axis ``(3,)`` of the line formation centred at ``centre`` (m) for user ground positions ``(2, 2)``."""
        ground = np.column_stack([users, np.zeros(2)])
        to_ris = _unit(self.scenario.ris_center - centre)
        differences = _unit(ground - centre) - to_ris  # (2, 3): u_K - u_S, u_J - u_S
        shape = self.parameters.shape
        if shape == "fixed":
            return np.array([1.0, 0.0, 0.0])
        other = differences[1] if shape == "coherent" else np.array([0.0, 0.0, 1.0])
        axis = np.cross(differences[0], other)
        return _unit(axis) if np.linalg.norm(axis) > 1e-9 else np.array([1.0, 0.0, 0.0])

    def excitation(self, positions: np.ndarray, users: np.ndarray) -> np.ndarray:
        """Excitation weights ``(N,)`` of the UAVs at ``positions`` ``(N, 3)`` (m) for user positions ``(2, 2)``."""
        p = self.parameters
        if p.excitation_threshold <= -1.0:
            return np.ones(self.n_uavs)
        centre = positions.mean(axis=0)
        towards = _unit(np.append(users[0], 0.0) - centre) - _unit(self.scenario.ris_center - centre)
        phases = self.scenario.wavenumber * ((positions - centre) @ towards)
        resultant = np.angle(np.exp(1j * phases).sum())
        aligned = np.cos(phases - resultant) >= p.excitation_threshold
        return np.where(aligned, 1.0, p.excitation_floor)

    def begin_slot(
        self, observation: np.ndarray, row: int, episode_start: bool
    ) -> tuple[np.ndarray, np.ndarray, FormationMemory]:
        """Decode one env's observation and move its memory on: UAV positions ``(N, 3)`` (m), the users'
        predicted positions after the slot ``(2, 2)`` (m) and the env's memory (:meth:`formation_actions`)."""
        positions, users = self.uav_positions(observation), self.user_positions(observation)
        memory = self._memory.get(row)
        if episode_start or memory is None or np.abs(users - memory.users).max() > EPISODE_JUMP_M:
            memory = self._memory[row] = FormationMemory(users.copy())
        predicted = self.predicted_users(users, memory)
        memory.users = users.copy()
        return positions, predicted, memory

    def formation_actions(self, positions: np.ndarray, users: np.ndarray, memory: FormationMemory) -> np.ndarray:
        """Physical actions ``(N, 4)`` that fly the UAVs at ``positions`` ``(N, 3)`` (m) to the line formation for
        user ground positions ``users`` ``(2, 2)`` (m) after the slot; moves ``memory`` on (centre, axis)."""
        config, p = self.config, self.parameters
        centre = self._centre(users, memory)
        axis = self.line_axis(centre, users)
        if memory.axis is not None and float(axis @ memory.axis) < 0.0:
            axis = -axis  # the same end first as last slot, so that the UAVs keep their places in the line
        memory.axis = axis
        slots = centre + self.offsets[:, None] * axis
        targets = np.empty_like(slots)
        targets[np.argsort(positions @ axis, kind="stable")] = slots
        to_target = targets - positions
        dt = config.slot_s
        horizontal = np.hypot(to_target[:, 0], to_target[:, 1])
        cap = max(p.approach_speed_mps, p.orbit_speed_mps + p.centre_speed_mps + 1.0)
        speed = np.clip(
            np.minimum(horizontal / dt, cap), config.min_horizontal_speed_mps, config.max_horizontal_speed_mps
        )
        climb = np.clip(to_target[:, 2] / dt, -config.max_vertical_speed_mps, config.max_vertical_speed_mps)
        heading = np.arctan2(to_target[:, 1], to_target[:, 0])
        arrived = positions + dt * np.column_stack([speed * np.cos(heading), speed * np.sin(heading), climb])
        if p.separation_yield:
            waits = self.waiting(positions, arrived)
            speed[waits], climb[waits], arrived[waits] = config.min_horizontal_speed_mps, 0.0, positions[waits]
        memory.formed = memory.formed or bool(np.all(np.linalg.norm(arrived - targets, axis=1) < FORMED_M))
        return np.column_stack([self.excitation(arrived, users), speed, heading, climb])

    def waiting(self, positions: np.ndarray, arrived: np.ndarray) -> np.ndarray:
        """The UAVs that wait in place for the slot under ``separation_yield``, bool shape ``(N,)``: each moving
        UAV whose position after the slot, ``arrived`` ``(N, 3)`` (m), would be closer than ``min_separation_m``
        (plus half of :data:`SEPARATION_SLACK_M`) to a lower-numbered moving UAV's; ``positions`` ``(N, 3)`` (m)
        are those before it. The lowest-numbered UAV of such a group always flies, so that no pair holds each
        other for good."""
        moving = np.any(arrived != positions, axis=1)
        conflict = close_pairs(arrived, self.config.min_separation_m + SEPARATION_SLACK_M / 2)
        conflict &= moving[:, None] & moving[None, :]
        return np.asarray(np.tril(conflict, k=-1).any(axis=1))

    def observation_actions(self, observation: np.ndarray, row: int, episode_start: bool) -> np.ndarray:
        positions, predicted, memory = self.begin_slot(observation, row, episode_start)
        return self.formation_actions(positions, predicted, memory)


def scenario_key(config: ScenarioConfig) -> str:
    """The key of a scenario in :data:`PARAMETERS_FILE`: its :data:`KEY_FIELDS`, e.g.
    ``"n_uavs=8,ris_rows=6,ris_cols=10,direct_blockage_db=0"``."""
    return ",".join(f"{name}={getattr(config, name):g}" for name in KEY_FIELDS)


def found_parameters(path: Path = PARAMETERS_FILE) -> dict[str, dict[str, Any]]:
    """The entries of a parameters file, scenario key -> ``{"parameters": ..., ...}`` (empty if it is missing).

    :raises ValueError: naming the file when it is not a parameters file.
    """
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
        scenarios = data["scenarios"]
        if not isinstance(scenarios, dict) or not all("parameters" in e for e in scenarios.values()):
            raise TypeError("every scenario needs its 'parameters'")
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path} is not a best_scripted parameters file ({error})") from error
    return scenarios


def _nearest_key(config: ScenarioConfig, keys: list[str]) -> str:
    """The found scenario closest to ``config``: the same blockage first, then the nearest N_M, then N_S."""

    def distance(key: str) -> tuple[float, ...]:
        fields = dict(item.split("=") for item in key.split(","))
        return (
            abs(float(fields["direct_blockage_db"]) - config.direct_blockage_db),
            abs(float(fields["n_uavs"]) - config.n_uavs),
            abs(float(fields["ris_rows"]) * float(fields["ris_cols"]) - config.n_ris_elements),
        )

    return min(keys, key=distance)


class BestScriptedPolicy(FormationPolicy):
    """The family at the parameters found for the scenario (``python -m experiments references search``).

    :param config: the scenario.
    :param strict: refuse a scenario without its own found parameters (``ValueError`` naming its key and the
        file); otherwise (the default, so that every scenario can be evaluated) fall back, with a warning,
        to the found scenario nearest to it: the same ``direct_blockage_db`` first, then the nearest
        ``n_uavs``, then the nearest N_S. ``parameters_key`` says which entry was used.
    :param path: the parameters file (:data:`PARAMETERS_FILE`).
    """

    name = "best_scripted"

    def __init__(self, config: ScenarioConfig, strict: bool = False, path: Path = PARAMETERS_FILE) -> None:
        key = scenario_key(config)
        found = found_parameters(path)
        if key not in found:
            if strict or not found:
                raise ValueError(
                    f"best_scripted has no parameters for the scenario {key} in {path} (found: {sorted(found)}); "
                    f"run `python -m experiments references search` for it"
                )
            used = _nearest_key(config, list(found))
            warnings.warn(f"best_scripted: no parameters for {key}; using those found for {used}", stacklevel=2)
            key = used
        self.parameters_key = key
        super().__init__(config, FormationParameters.from_dict(found[key]["parameters"], f"{path} [{key}]"))
