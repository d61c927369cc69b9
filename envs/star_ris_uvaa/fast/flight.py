"""Compiled flight controller of one slot: the UAVs' clipped move (constraints 17c-17e), the slot energy
(eqs. 14-15), the separation hold and the collision count (constraint 17f).

Each kernel mirrors one reference function, in the same order of operations:
:func:`star_ris_uvaa.physics.geometry.hold_separation` and ``close_pairs``, and
:func:`star_ris_uvaa.physics.energy.slot_energy`; :mod:`.slot` calls them at the start of its slot.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .layout import (
    P_ACT_HI,
    P_ACT_LO,
    P_AREA_HI,
    P_AREA_LO,
    P_BLADE,
    P_DT,
    P_HALF_MASS,
    P_INDUCED,
    P_MG,
    P_MIN_SEP,
    P_PARASITE,
    P_TIP_SQ,
    P_V0_2,
    P_V0_4,
    ROW_ENERGY,
    ROW_SPEED,
)


@numba.njit(cache=True)
def move_uavs(
    actions: np.ndarray,
    positions: np.ndarray,
    previous_speed: np.ndarray,
    params: np.ndarray,
    new_positions: np.ndarray,
    moved: np.ndarray,
    block: np.ndarray,
    out_of_bounds: np.ndarray,
    currents: np.ndarray,
) -> bool:
    """Clip the actions, move the UAVs, energy of eq. 15; returns whether all ``I_m`` lie in ``[0, 1]`` (17b)."""
    dt = params[P_DT]
    excitation_ok = True
    act = np.empty(4)
    for m in range(positions.shape[0]):
        for i in range(4):  # np.clip(actions, action_low, action_high)
            act[i] = min(max(actions[m, i], params[P_ACT_LO + i]), params[P_ACT_HI + i])
        currents[m] = act[0]
        excitation_ok = excitation_ok and 0.0 <= act[0] <= 1.0
        step = (act[1] * math.cos(act[2]), act[1] * math.sin(act[2]), act[3])  # (v cos phi, v sin phi, omega)
        outside = False
        for i in range(3):
            intended = positions[m, i] + dt * step[i]
            low, high = params[P_AREA_LO + i], params[P_AREA_HI + i]
            outside = outside or intended < low or intended > high
            new_positions[m, i] = min(max(intended, low), high)
            moved[m, i] = new_positions[m, i] - positions[m, i]
        out_of_bounds[m] = outside
        _slot_energy(m, moved, previous_speed, params, block)
    return excitation_ok


@numba.njit(cache=True)
def _slot_energy(m: int, moved: np.ndarray, previous_speed: np.ndarray, params: np.ndarray, block: np.ndarray) -> None:
    """UAV ``m``'s 3D speed and slot energy (eqs. 14-15) from its displacement ``moved[m]``, into ``block``."""
    dt = params[P_DT]
    horizontal = math.hypot(moved[m, 0], moved[m, 1]) / dt
    speed = math.sqrt(moved[m, 0] * moved[m, 0] + moved[m, 1] * moved[m, 1] + moved[m, 2] * moved[m, 2]) / dt
    # Propulsion power of eq. 14 (physics.energy.propulsion_power), then eq. 15.
    v2 = horizontal * horizontal
    blade = params[P_BLADE] * (1.0 + 3.0 * v2 / params[P_TIP_SQ])
    induced = params[P_INDUCED] * math.sqrt(math.sqrt(1.0 + v2 * v2 / params[P_V0_4]) - v2 / params[P_V0_2])
    power = blade + induced + params[P_PARASITE] * v2 * horizontal
    kinetic = params[P_HALF_MASS] * (speed * speed - previous_speed[m] * previous_speed[m])
    block[ROW_ENERGY, m] = power * dt + kinetic + params[P_MG] * moved[m, 2]
    block[ROW_SPEED, m] = speed


@numba.njit(cache=True)
def hold_separation(
    positions: np.ndarray,
    previous_speed: np.ndarray,
    params: np.ndarray,
    new_positions: np.ndarray,
    moved: np.ndarray,
    block: np.ndarray,
    held: np.ndarray,
) -> None:
    """physics.geometry.hold_separation on the moved UAVs, then the held UAVs' speed and energy again (a zero move)."""
    n = positions.shape[0]
    min_separation = params[P_MIN_SEP]
    held[:] = False
    newly = np.zeros(n, dtype=np.bool_)
    moving = np.zeros(n, dtype=np.bool_)
    for m in range(n):
        moving[m] = moved[m, 0] != 0.0 or moved[m, 1] != 0.0 or moved[m, 2] != 0.0
    for _ in range(n):
        newly[:] = False
        for m in range(n):
            for q in range(m + 1, n):
                if _too_close(new_positions, m, q, min_separation):
                    newly[m] = newly[m] or (moving[m] and not held[m])
                    newly[q] = newly[q] or (moving[q] and not held[q])
        if not newly.any():
            break
        for m in range(n):
            if newly[m]:
                held[m] = True
                for i in range(3):
                    new_positions[m, i] = positions[m, i]
                    moved[m, i] = 0.0
                _slot_energy(m, moved, previous_speed, params, block)


@numba.njit(cache=True)
def _too_close(positions: np.ndarray, m: int, q: int, min_separation: float) -> bool:
    """Whether UAVs ``m`` and ``q`` are closer than ``min_separation`` (physics.geometry.close_pairs)."""
    d0 = positions[m, 0] - positions[q, 0]
    d1 = positions[m, 1] - positions[q, 1]
    d2 = positions[m, 2] - positions[q, 2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < min_separation


@numba.njit(cache=True)
def count_collisions(positions: np.ndarray, min_separation: float, counts: np.ndarray) -> None:
    """``sum_m' C_mm'`` of constraint 17f (physics.geometry.close_pairs summed over a row)."""
    n = positions.shape[0]
    counts[:] = 0
    for m in range(n):
        for q in range(m + 1, n):
            if _too_close(positions, m, q, min_separation):
                counts[m] += 1
                counts[q] += 1
