"""The numpy reference of one slot's steps, in the order :meth:`.core.UvaaSimulator.step` takes them.

:func:`fly` moves the UAVs (clipped to the flight box, the separation hold, eq. 15's energy),
:func:`slot_reward_terms` gives eq. 21's per-UAV terms, and :func:`reference_feasibility` the flags of the
constraints 17b-17f and 17i-17k that :func:`.core.slot_info` reports. None of them draws a random number or
changes the simulator's state; the compiled twins are in :mod:`.fast.slot` and :mod:`.fast.flight`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import ScenarioConfig
from .physics.constants import TWO_PI
from .physics.energy import slot_energy
from .physics.geometry import close_pairs, hold_separation, outside_box
from .reward import reward_terms
from .ris_control import RisConfiguration
from .scenario import Scenario


@dataclass(frozen=True)
class Flight:
    """The UAVs' move of one slot, each entry per UAV.

    :param positions: positions after the move, shape ``(N, 3)`` (m).
    :param moved: displacement of the slot, shape ``(N, 3)`` (m).
    :param speed_3d: 3-D speed of the slot, shape ``(N,)`` (m/s).
    :param energy: eq. 15's slot energy ``E_m``, shape ``(N,)`` (J).
    :param out_of_bounds: flag of a move clipped to the flight box, bool shape ``(N,)``.
    :param held: flag of a move refused by the separation hold, bool shape ``(N,)``.
    :param collisions: count of UAVs closer than ``min_separation_m``, int shape ``(N,)``.
    """

    positions: np.ndarray
    moved: np.ndarray
    speed_3d: np.ndarray
    energy: np.ndarray
    out_of_bounds: np.ndarray
    held: np.ndarray
    collisions: np.ndarray


def fly(
    config: ScenarioConfig, scn: Scenario, positions: np.ndarray, previous_speed: np.ndarray, actions: np.ndarray
) -> Flight:
    """Move the UAVs for one slot.

    :param config: the scenario's settings (slot length, separation, mass).
    :param scn: the scenario (flight box, rotorcraft model).
    :param positions: positions before the move, shape ``(N, 3)`` (m).
    :param previous_speed: 3-D speed of the previous slot, shape ``(N,)`` (m/s).
    :param actions: physical actions ``(I_m, v_m, phi_m, omega_m)`` clipped to their bounds, shape ``(N, 4)``.
    """
    _, speed, heading, climb_rate = actions.T
    dt = config.slot_s
    intended = positions + dt * np.column_stack([speed * np.cos(heading), speed * np.sin(heading), climb_rate])
    out_of_bounds = outside_box(intended, scn.area_low, scn.area_high)
    after = np.clip(intended, scn.area_low, scn.area_high)
    held = np.zeros(len(after), dtype=bool)
    if config.separation_constraint == "hold":
        after, held = hold_separation(positions, after, config.min_separation_m)
    moved = after - positions
    horizontal_speed = np.hypot(moved[:, 0], moved[:, 1]) / dt
    speed_3d = np.linalg.norm(moved, axis=1) / dt
    energy = slot_energy(
        horizontal_speed, speed_3d, previous_speed, moved[:, 2], dt, config.uav_mass_kg, scn.rotorcraft
    )
    collisions = close_pairs(after, config.min_separation_m).sum(axis=1)
    return Flight(after, moved, speed_3d, energy, out_of_bounds, held, collisions)


def slot_reward_terms(
    config: ScenarioConfig, scn: Scenario, flight: Flight, rate_total: float, slot: int
) -> dict[str, np.ndarray]:
    """Eq. 21's per-UAV terms of one slot and their ``"total"``, each shape ``(N,)``.

    :param config: the scenario's settings (weights, scales, penalties).
    :param scn: the scenario (STAR-RIS centre, reference point, energy scale).
    :param flight: the slot's move.
    :param rate_total: the slot's sum rate (bit/s).
    :param slot: the slot being completed (1-based).
    """
    return reward_terms(
        sum_rate_bps=rate_total,
        energy_j=flight.energy,
        positions=flight.positions,
        displacements=flight.moved,
        out_of_bounds=flight.out_of_bounds,
        collision_counts=flight.collisions,
        ris_center=scn.ris_center,
        reference_point=scn.reference_point,
        area_half_diagonal=scn.area_half_diagonal,
        slot=slot,
        rate_weight=config.rate_weight,
        energy_weight=config.energy_weight,
        rate_scale_bps=config.rate_scale_bps,
        energy_scale_j=scn.energy_scale,
        proximity_weight=config.proximity_weight,
        boundary_weight=config.boundary_weight,
        penalty_epsilon=config.penalty_epsilon,
        penalty_ramp_slots=config.penalty_ramp_slots or config.horizon,
        penalties_add=config.infeasible_reward == "add",
        penalise_out_of_bounds=config.area_constraint == "penalty",
    )


def reference_feasibility(currents: np.ndarray, flight: Flight, ris: RisConfiguration) -> dict[str, bool]:
    """The constraints' flags that :func:`.core.slot_info` takes as ``feasible``.

    :param currents: excitation weights ``I_m`` flown, shape ``(N,)`` (17b).
    :param flight: the slot's move (17c-17e: no move clipped; 17f: no UAVs too close).
    :param ris: the STAR-RIS configuration of the slot (17i: phases in ``[0, 2 pi)``; 17j-17k: splits in ``[0, 1]``).
    """
    return {
        "excitation_17b": bool(np.all((currents >= 0.0) & (currents <= 1.0))),
        "area_17c_17e": not bool(flight.out_of_bounds.any()),
        "separation_17f": not bool(flight.collisions.any()),
        "ris_phases_17i": bool(
            np.all((ris.reflection_phase >= 0) & (ris.reflection_phase < TWO_PI))
            and np.all((ris.transmission_phase >= 0) & (ris.transmission_phase < TWO_PI))
        ),
        "ris_split_17j_17k": bool(np.all((ris.reflection_split >= 0) & (ris.reflection_split <= 1))),
    }
