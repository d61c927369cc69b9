"""The slot-cost estimate and the warning for a scenario whose slots will be very slow."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest

import star_ris_uvaa
from star_ris_uvaa.cost import SLOW_SLOT_SECONDS, T_ELEMENT_CANDIDATE, SlowScenarioWarning, estimate_slot_seconds


def test_the_estimate_grows_with_elements_times_candidates_and_uavs() -> None:
    """From the default (60 elements, 3 x 5 candidates, 8 UAVs): 60 more elements add 60 x 15 element-
    candidates, 2 more amplitude candidates add 60 x 10, and more UAVs add their pairs."""
    base = estimate_slot_seconds(star_ris_uvaa.ScenarioConfig())
    assert base < 1e-3
    rows = estimate_slot_seconds(star_ris_uvaa.ScenarioConfig(ris_rows=12)) - base
    amplitudes = estimate_slot_seconds(star_ris_uvaa.ScenarioConfig(atso_amplitude_candidates=5)) - base
    assert rows == pytest.approx(T_ELEMENT_CANDIDATE * 60 * 15, rel=1e-9)
    assert amplitudes == pytest.approx(T_ELEMENT_CANDIDATE * 60 * 10, rel=1e-9)
    assert estimate_slot_seconds(star_ris_uvaa.ScenarioConfig(n_uavs=64)) > base


def test_a_very_slow_scenario_is_warned_about_with_its_estimate() -> None:
    largest = star_ris_uvaa.ScenarioConfig(
        n_uavs=256, ris_rows=1024, ris_cols=1024, atso_amplitude_candidates=65, atso_phase_candidates=65
    )
    assert estimate_slot_seconds(largest) > 60 * SLOW_SLOT_SECONDS  # minutes per slot
    with pytest.warns(SlowScenarioWarning, match=r"estimated at \d+ s .*400 x 400 STAR-RIS elements x 25 x 5 ATSO"):
        gym.make("StarRisUvaa-v0", ris_rows=400, ris_cols=400, atso_amplitude_candidates=25)


def test_the_default_and_moderate_scenarios_are_not_warned_about() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", SlowScenarioWarning)
        gym.make("StarRisUvaa-v0")
        star_ris_uvaa.parallel_env(n_uavs=64, ris_rows=24, ris_cols=40)
