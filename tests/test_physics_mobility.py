"""Gauss-Markov user mobility (docs/modelling.md sec. 5): regions, speed statistics, wall reflections."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ndtr
from scipy.stats import norm

from star_ris_uvaa.physics.mobility import (
    GaussMarkovParameters,
    UserMotionState,
    gauss_markov_step,
    initial_user_state,
)

DEFAULT_REGIONS = np.array([[[1480.0, 1400.0], [1530.0, 1490.0]], [[1480.0, 1510.0], [1530.0, 1600.0]]])


def unbounded_regions(n: int) -> np.ndarray:
    return np.tile(np.array([[[-1e12, -1e12], [1e12, 1e12]]]), (n, 1, 1))


def stationary_mean_speed(a: float, mean: float, std: float, h: float = 0.004, upper: float = 6.0) -> float:
    """Mean of the stationary law of ``s' = max(a s + (1 - a) mean + sqrt(1 - a^2) std N(0, 1), 0)``.

    An independent computation: the law is an atom at 0 plus a density on ``(0, upper)`` discretised in
    cells of width ``h``; the transition kernel is integrated exactly over each cell (normal CDFs) and
    iterated to its fixed point.
    """
    innovation = std * math.sqrt(1.0 - a * a)
    centres = np.arange(h / 2, upper, h)
    edges = np.arange(0.0, upper + h / 2, h)
    sources = np.concatenate([[0.0], centres])
    cdf = ndtr((edges[None, :] - (a * sources + (1 - a) * mean)[:, None]) / innovation)
    kernel = np.column_stack([cdf[:, 0], np.diff(cdf, axis=1)])  # atom at 0, then the cells
    law = np.concatenate([[0.0], norm.pdf(centres, mean, std) * h])
    law[0] = 1.0 - law[1:].sum()
    for _ in range(100):  # converges geometrically, at a rate of about a per iteration
        law, previous = law @ kernel, law
    assert abs(law.sum() - 1.0) < 1e-6 and np.abs(law - previous).sum() < 1e-7
    return float(law @ sources)


def test_initial_state_uniform_in_regions(rng: np.random.Generator) -> None:
    regions = np.tile(DEFAULT_REGIONS, (2000, 1, 1))
    params = GaussMarkovParameters()
    state = initial_user_state(regions, params, rng)
    low, high = regions[:, 0], regions[:, 1]
    assert np.all((state.positions >= low) & (state.positions <= high))
    # Uniform: the normalised position has mean 1/2 with SE sqrt(1/12 / n).
    unit = (state.positions - low) / (high - low)
    assert np.all(np.abs(unit.mean(axis=0) - 0.5) < 5 * math.sqrt(1 / 12 / len(regions)))
    np.testing.assert_array_equal(state.speeds, params.mean_speed)
    assert np.all(np.abs(state.directions) <= np.pi)
    np.testing.assert_array_equal(state.mean_directions, state.directions)


def test_users_never_leave_their_regions_over_long_runs(rng: np.random.Generator) -> None:
    # Fast users in small regions hit the walls every few slots; the default parameters in the default regions.
    small = np.tile(np.array([[[0.0, 0.0], [3.0, 1.0]], [[10.0, -5.0], [10.5, 5.0]]]), (100, 1, 1))
    fast = GaussMarkovParameters(memory=0.9, mean_speed=2.0, speed_std=1.5, direction_std=1.0)
    default = np.tile(DEFAULT_REGIONS, (50, 1, 1))
    for regions, params, steps in ((small, fast, 3000), (default, GaussMarkovParameters(), 3000)):
        state = initial_user_state(regions, params, rng)
        low, high = regions[:, 0], regions[:, 1]
        for _ in range(steps):
            state = gauss_markov_step(state, regions, params, 1.0, rng)
            assert np.all((state.positions >= low) & (state.positions <= high))
            assert np.all(state.speeds >= 0.0)


def test_long_run_mean_speed_matches_the_clipped_stationary_law(rng: np.random.Generator) -> None:
    """Defaults a = 0.8, s_mean = 1, sigma_s = 0.5: clipping at 0 raises the mean slightly above s_mean.

    Tolerance: 5 standard errors of a time-and-user average of an AR(1) sequence with coefficient a,
    ``sigma_s sqrt((1 + a) / (1 - a) / (U T))``.
    """
    params = GaussMarkovParameters()
    expected = stationary_mean_speed(params.memory, params.mean_speed, params.speed_std)
    assert params.mean_speed < expected < params.mean_speed + 0.02
    users, burn_in, steps = 2000, 100, 500
    regions = unbounded_regions(users)
    state = initial_user_state(regions, params, rng)
    total = 0.0
    for step in range(burn_in + steps):
        state = gauss_markov_step(state, regions, params, 1.0, rng)
        if step >= burn_in:
            total += state.speeds.sum()
    measured = total / (users * steps)
    a = params.memory
    se = params.speed_std * math.sqrt((1 + a) / (1 - a) / (users * steps))
    assert abs(measured - expected) < 5 * se


def test_unclipped_speed_has_the_configured_mean_and_std(rng: np.random.Generator) -> None:
    """With s_mean = 10 sigma_s clipping never acts: the stationary law is N(s_mean, sigma_s^2)."""
    params = GaussMarkovParameters(memory=0.6, mean_speed=2.0, speed_std=0.2, direction_std=0.3)
    users, steps = 1000, 400
    regions = unbounded_regions(users)
    state = initial_user_state(regions, params, rng)
    samples = np.empty((steps, users))
    for step in range(steps + 50):
        state = gauss_markov_step(state, regions, params, 1.0, rng)
        if step >= 50:
            samples[step - 50] = state.speeds
    n, a, s = users * steps, params.memory, params.speed_std
    assert abs(samples.mean() - params.mean_speed) < 5 * s * math.sqrt((1 + a) / (1 - a) / n)
    # Sample variance of an AR(1): SE ~ sqrt(2 s^4 (1 + a^2) / (1 - a^2) / n).
    assert abs(samples.var() - s**2) < 5 * math.sqrt(2 * s**4 * (1 + a * a) / (1 - a * a) / n)


def test_position_update_uses_previous_speed_and_direction(rng: np.random.Generator) -> None:
    params = GaussMarkovParameters()
    regions = unbounded_regions(20)
    state = initial_user_state(regions, params, rng)
    for _ in range(50):
        before = UserMotionState(
            state.positions.copy(), state.speeds.copy(), state.directions.copy(), state.mean_directions.copy()
        )
        dt = 0.7
        state = gauss_markov_step(before, regions, params, dt, rng)
        expected = before.positions + dt * before.speeds[:, None] * np.column_stack(
            [np.cos(before.directions), np.sin(before.directions)]
        )
        np.testing.assert_allclose(state.positions, expected, rtol=1e-12)
        np.testing.assert_array_equal(state.mean_directions, before.mean_directions)  # no wall, no change
        # The input state is not modified.
        assert state.positions is not before.positions


def test_gauss_markov_recursion_of_speed_and_direction() -> None:
    """One step written out with the same normals: s' = max(a s + (1-a) s_mean + sqrt(1-a^2) sigma_s n0, 0)."""
    params = GaussMarkovParameters(memory=0.7, mean_speed=1.5, speed_std=0.4, direction_std=0.2)
    regions = unbounded_regions(3)
    state = UserMotionState(
        np.zeros((3, 2)), np.array([0.1, 1.0, 3.0]), np.array([0.0, 1.0, -2.0]), np.array([0.5, 0.5, 0.5])
    )
    noise = np.random.default_rng(7).standard_normal((2, 3))
    new = gauss_markov_step(state, regions, params, 1.0, np.random.default_rng(7))
    a, root = params.memory, math.sqrt(1 - params.memory**2)
    speeds = np.maximum(a * state.speeds + (1 - a) * params.mean_speed + root * params.speed_std * noise[0], 0.0)
    directions = a * state.directions + (1 - a) * state.mean_directions + root * params.direction_std * noise[1]
    np.testing.assert_allclose(new.speeds, speeds, rtol=1e-12)
    np.testing.assert_allclose(new.directions, directions, rtol=1e-12)


@pytest.mark.parametrize(
    ("start", "direction", "expected_position", "expected_direction"),
    [
        ((9.5, 5.0), 0.0, (8.5, 5.0), np.pi),  # +x into the x_high wall: x -> 2 x_high - x, d -> pi - d
        ((0.5, 5.0), np.pi, (1.5, 5.0), 0.0),  # -x into the x_low wall
        ((5.0, 9.5), np.pi / 2, (5.0, 8.5), -np.pi / 2),  # +y into the y_high wall: d -> -d
        ((5.0, 0.5), -np.pi / 2, (5.0, 1.5), np.pi / 2),  # -y into the y_low wall
    ],
)
def test_wall_reflection_mirrors_position_and_direction(
    start: tuple[float, float], direction: float, expected_position: tuple[float, float], expected_direction: float
) -> None:
    # memory = 1: no noise, constant speed and heading, so the only change is the reflection.
    params = GaussMarkovParameters(memory=1.0, mean_speed=2.0, speed_std=0.5, direction_std=0.3)
    regions = np.array([[[0.0, 0.0], [10.0, 10.0]]])
    state = UserMotionState(np.array([start]), np.array([2.0]), np.array([direction]), np.array([direction]))
    new = gauss_markov_step(state, regions, params, 1.0, np.random.default_rng(0))
    np.testing.assert_allclose(new.positions[0], expected_position, atol=1e-12)
    np.testing.assert_allclose(np.cos(new.directions[0]), math.cos(expected_direction), atol=1e-12)
    np.testing.assert_allclose(np.sin(new.directions[0]), math.sin(expected_direction), atol=1e-12)
    np.testing.assert_allclose(new.mean_directions, new.directions, atol=1e-12)
    # The next step moves back into the region, away from the wall.
    after = gauss_markov_step(new, regions, params, 1.0, np.random.default_rng(0))
    assert np.linalg.norm(after.positions[0] - np.array(start)) > np.linalg.norm(new.positions[0] - np.array(start))


def test_mobility_is_reproducible_under_a_seed() -> None:
    params = GaussMarkovParameters()
    runs = []
    for _ in range(2):
        rng = np.random.default_rng(42)
        state = initial_user_state(DEFAULT_REGIONS, params, rng)
        for _ in range(100):
            state = gauss_markov_step(state, DEFAULT_REGIONS, params, 1.0, rng)
        runs.append(state.positions)
    np.testing.assert_array_equal(runs[0], runs[1])
