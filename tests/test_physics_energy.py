"""Rotary-wing propulsion power (eq. 14) and 3D slot energy (eq. 15) with the standard parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.physics.energy import (
    RotorcraftParameters,
    max_endurance_speed,
    max_range_speed,
    propulsion_power,
    slot_energy,
)

# Zeng, Xu and Zhang (2019), Table I (docs/modelling.md sec. 2).
DELTA, RHO_AIR, SOLIDITY, AREA, OMEGA, RADIUS = 0.012, 1.225, 0.05, 0.503, 300.0, 0.4
K_INDUCED, WEIGHT, U_TIP, V0, D0 = 0.1, 20.0, 120.0, 4.03, 0.6
P_B = DELTA / 8 * RHO_AIR * SOLIDITY * AREA * OMEGA**3 * RADIUS**3
P_I = (1 + K_INDUCED) * WEIGHT**1.5 / math.sqrt(2 * RHO_AIR * AREA)


def power_written_out(v: float) -> float:
    """Eq. 14 term by term."""
    blade = P_B * (1 + 3 * v**2 / U_TIP**2)
    induced = P_I * math.sqrt(math.sqrt(1 + v**4 / (4 * V0**4)) - v**2 / (2 * V0**2))
    parasite = 0.5 * D0 * RHO_AIR * SOLIDITY * AREA * v**3
    return blade + induced + parasite


def test_standard_parameters_match_reference_and_config() -> None:
    params = RotorcraftParameters()
    assert params == ScenarioConfig().rotorcraft
    assert params.blade_profile_power == pytest.approx(P_B, rel=1e-12)
    assert params.induced_power == pytest.approx(P_I, rel=1e-12)
    assert params.blade_profile_power == pytest.approx(79.856, abs=1e-3)
    assert params.induced_power == pytest.approx(88.628, abs=1e-3)


def test_hover_power_is_blade_plus_induced() -> None:
    params = RotorcraftParameters()
    hover = float(propulsion_power(0.0, params))
    assert hover == pytest.approx(params.blade_profile_power + params.induced_power, rel=1e-12)
    assert hover == pytest.approx(168.48, abs=5e-3)


def test_power_formula_term_by_term() -> None:
    params = RotorcraftParameters()
    speeds = np.array([0.0, 0.5, 3.0, 4.03, 10.0, 18.3, 25.0, 40.0])
    np.testing.assert_allclose(propulsion_power(speeds, params), [power_written_out(v) for v in speeds], rtol=1e-12)
    assert propulsion_power(speeds.reshape(2, 4), params).shape == (2, 4)


def test_max_endurance_and_max_range_speeds_are_the_argmins() -> None:
    params = RotorcraftParameters()
    grid = np.linspace(0.0, 60.0, 600_001)  # 1e-4 m/s resolution
    power = np.array([power_written_out(v) for v in grid[::100]])  # coarse check of the written-out formula
    np.testing.assert_allclose(propulsion_power(grid[::100], params), power, rtol=1e-12)
    dense = propulsion_power(grid, params)
    v_me = max_endurance_speed(params)
    assert v_me == pytest.approx(grid[np.argmin(dense)], abs=2e-4)
    assert v_me == pytest.approx(10.21, abs=5e-3)
    assert float(propulsion_power(v_me, params)) == pytest.approx(126.0, abs=0.05)
    assert float(propulsion_power(v_me, params)) <= dense.min() + 1e-9
    per_metre = dense[1:] / grid[1:]
    v_mr = max_range_speed(params)
    assert v_mr == pytest.approx(grid[1:][np.argmin(per_metre)], abs=2e-4)
    assert v_mr == pytest.approx(18.29, abs=1e-2)  # 18.295: docs/modelling.md truncates to 18.29
    # P is decreasing below v_me and increasing above it (a single minimum on [0, 60]).
    assert np.all(np.diff(dense[grid < v_me - 1e-3]) < 0) and np.all(np.diff(dense[grid > v_me + 1e-3]) > 0)


def test_slot_energy_terms_of_eq15(rng: np.random.Generator) -> None:
    params = RotorcraftParameters()
    n, dt, mass = 6, 1.0, 2.0
    horizontal = rng.uniform(0, 20, n)
    climb = rng.uniform(-5, 5, n) * dt
    speed = np.hypot(horizontal, climb / dt)
    previous = rng.uniform(0, 20, n)
    energy = slot_energy(horizontal, speed, previous, climb, dt, mass, params)
    expected = [
        power_written_out(horizontal[m]) * dt + 0.5 * mass * (speed[m] ** 2 - previous[m] ** 2) + mass * 9.81 * climb[m]
        for m in range(n)
    ]
    np.testing.assert_allclose(energy, expected, rtol=1e-12)
    # Hovering for 2.5 s: the hover energy P(0) dt, no kinetic or potential change.
    hover = slot_energy(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), 2.5, mass, params)
    assert hover[0] == pytest.approx(2.5 * (P_B + P_I), rel=1e-12)
    # Climbing 3 m at constant speed adds exactly m g dz.
    climbing = slot_energy(np.zeros(1), np.full(1, 3.0), np.full(1, 3.0), np.full(1, 3.0), 1.0, mass, params)
    assert climbing[0] - hover[0] / 2.5 == pytest.approx(mass * 9.81 * 3.0, rel=1e-12)
