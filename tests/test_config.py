"""ScenarioConfig: defaults against docs/modelling.md, and every bad field against its documented error."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig

FIELDS = {spec.name: spec for spec in dataclasses.fields(ScenarioConfig)}


def _range_text(meta: Any) -> str:
    low, high = meta["low"], meta["high"]
    return f"[{'-inf' if low is None else low}, {'inf' if high is None else high}]"


def _bad_values() -> list[tuple[str, Any, list[str]]]:
    """(field, bad value, substrings the ValueError message must contain) for every field."""
    cases: list[tuple[str, Any, list[str]]] = []
    for name, spec in FIELDS.items():
        meta = spec.metadata
        if meta.get("boolean"):
            for bad in ("yes", 1, 0.0, None):
                cases.append((name, bad, [name, "must be a bool (True or False)"]))
            continue
        if "choices" in meta:
            cases.append((name, "no-such-choice", [name, "must be one of", *meta["choices"]]))
            cases.append((name, 3, [name, "must be one of"]))
            continue
        if meta.get("interval") or meta.get("vector"):
            size = 2 if meta.get("interval") else 3
            cases.append((name, (1.0,) * (size - 1), [name, f"sequence of {size} numbers"]))
            cases.append((name, "abc", [name, f"sequence of {size} numbers"]))
            cases.append((name, (math.nan,) * size, [name, "must be in", _range_text(meta)]))
            cases.append((name, (math.inf,) * size, [name, "must be in", _range_text(meta)]))
            cases.append((name, ("1",) * size, [name, "must be a number"]))
            if meta.get("interval"):
                cases.append((name, (10.0, 5.0), [name, "low < high"]))
                cases.append((name, (5.0, 5.0), [name, "low < high"]))
            if meta["low"] is not None:
                cases.append((name, (meta["low"] - 1.0,) * size, [name, "must be in", _range_text(meta)]))
            if meta.get("optional"):
                cases.append((name, (0.0, 0.0, 0.0), [name, "inside the UAV flight area"]))
            continue
        integer = meta.get("integer", False)
        text = _range_text(meta)
        kind = "an integer" if integer else "a number"
        cases.append((name, math.nan, [name, text]))
        cases.append((name, math.inf, [name, text]))
        cases.append((name, -math.inf, [name, text]))
        cases.append((name, True, [name, f"must be {kind}", text]))
        cases.append((name, "1", [name, f"must be {kind}", text]))
        cases.append((name, None, [name, f"must be {kind}", text]))
        if integer:
            cases.append((name, 2.5, [name, "must be an integer", text]))
        if meta["low"] is not None:
            delta = 1 if integer else max(abs(meta["low"]), 1.0)
            cases.append((name, meta["low"] - delta, [name, "must be in", text, meta["unit"]]))
        if meta["high"] is not None:
            delta = 1 if integer else max(abs(meta["high"]), 1.0)
            cases.append((name, meta["high"] + delta, [name, "must be in", text, meta["unit"]]))
        if meta.get("odd"):
            cases.append((name, 4, [name, "must be odd"]))
    return cases


BAD_VALUES = _bad_values()


def test_every_field_has_a_unit_and_is_covered_by_a_bad_value_case() -> None:
    for name, spec in FIELDS.items():
        assert spec.metadata.get("unit"), f"{name} has no unit"
    assert {name for name, _, _ in BAD_VALUES} == set(FIELDS)


@pytest.mark.parametrize(("name", "value", "expected"), BAD_VALUES, ids=[f"{n}={v!r}" for n, v, _ in BAD_VALUES])
def test_bad_field_raises_value_error_naming_field_and_range(name: str, value: Any, expected: list[str]) -> None:
    with pytest.raises(ValueError) as error:
        ScenarioConfig.from_kwargs(**{name: value})
    message = str(error.value)
    for part in expected:
        assert str(part) in message, f"{part!r} not in {message!r}"


@pytest.mark.parametrize("name", ["n_uavs", "carrier_hz", "atso_objective", "uav_area_x_m"])
def test_bad_field_is_rejected_by_both_envs_and_gymnasium_make(name: str) -> None:
    value = next(v for n, v, _ in BAD_VALUES if n == name)
    with pytest.raises(ValueError, match=name):
        star_ris_uvaa.StarRisUvaaEnv(**{name: value})
    with pytest.raises(ValueError, match=name):
        star_ris_uvaa.parallel_env(**{name: value})
    with pytest.raises(ValueError, match=name):
        gymnasium.make(star_ris_uvaa.ENV_ID, **{name: value})


def test_unknown_keys_raise_value_error_listing_them_and_the_valid_fields() -> None:
    with pytest.raises(ValueError) as error:
        ScenarioConfig.from_kwargs(n_uav=3, bogus_field=1)
    message = str(error.value)
    assert "['bogus_field', 'n_uav']" in message
    assert "valid fields" in message and "n_uavs" in message
    for build in (star_ris_uvaa.StarRisUvaaEnv, star_ris_uvaa.parallel_env):
        with pytest.raises(ValueError, match="bogus_field"):
            build(bogus_field=1)
    with pytest.raises(ValueError, match="bogus_field"):
        gymnasium.make(star_ris_uvaa.ENV_ID, bogus_field=1)
    with pytest.raises(ValueError, match="bogus_field"):
        ScenarioConfig().replace(bogus_field=1)


def test_cross_field_constraints() -> None:
    with pytest.raises(ValueError, match="min_horizontal_speed_mps must be <= max_horizontal_speed_mps"):
        ScenarioConfig(min_horizontal_speed_mps=10.0, max_horizontal_speed_mps=5.0)
    with pytest.raises(ValueError, match=r"atso_t_min must be in \[0, atso_t_init=0.5\]"):
        ScenarioConfig(atso_t_init=0.5, atso_t_min=0.6)
    with pytest.raises(ValueError, match="reference_point_m must lie inside the UAV flight area"):
        ScenarioConfig(reference_point_m=(1500.0, 1400.0, 95.0))
    # UAVs and user K on the reflection side of the STAR-RIS plane y = ris_center_m[1], user J beyond it.
    with pytest.raises(ValueError, match=r"user_k_area_y_m must satisfy y <= 1500\.0"):
        ScenarioConfig(user_k_area_y_m=(1400.0, 1510.0))
    with pytest.raises(ValueError, match=r"uav_area_y_m must satisfy y <= 1500\.0"):
        ScenarioConfig(uav_area_y_m=(1350.0, 1501.0))
    with pytest.raises(ValueError, match=r"user_j_area_y_m must satisfy y >= 1400\.0"):
        ScenarioConfig(
            ris_center_m=(1500.0, 1400.0, 20.0),
            uav_area_y_m=(1300.0, 1400.0),
            user_k_area_y_m=(1350.0, 1390.0),
            user_j_area_y_m=(1390.0, 1600.0),
        )
    # The same limits themselves are accepted.
    ScenarioConfig(min_horizontal_speed_mps=5.0, max_horizontal_speed_mps=5.0, atso_t_init=0.5, atso_t_min=0.5)
    assert ScenarioConfig(reference_point_m=(1450.0, 1450.0, 60.0)).reference_point == (1450.0, 1450.0, 60.0)


def test_defaults_match_reference_table() -> None:
    config = ScenarioConfig()
    assert config.n_uavs == 8 and config.min_separation_m == 0.5
    assert (config.uav_area_x_m, config.uav_area_y_m, config.uav_altitude_m) == (
        (1450.0, 1550.0),
        (1350.0, 1450.0),
        (60.0, 90.0),
    )
    assert config.ris_center_m == (1500.0, 1500.0, 20.0) and config.n_ris_elements == 60
    assert (config.user_k_area_x_m, config.user_k_area_y_m) == ((1480.0, 1530.0), (1400.0, 1490.0))
    assert (config.user_j_area_x_m, config.user_j_area_y_m) == ((1480.0, 1530.0), (1510.0, 1600.0))
    # lambda = c / f = 0.1249 m, rho = (lambda / 4 pi)^2 = -40.05 dB, sigma^2 = -92.0 dBm = 6.31e-13 W.
    assert config.wavelength_m == pytest.approx(299_792_458.0 / 2.4e9, rel=1e-12)
    assert config.wavelength_m == pytest.approx(0.1249, abs=5e-5)
    assert config.wavenumber_rad_m == pytest.approx(2 * np.pi / config.wavelength_m, rel=1e-12)
    assert 10 * np.log10(config.reference_gain) == pytest.approx(-40.05, abs=0.005)
    assert 10 * np.log10(config.noise_power_w) + 30 == pytest.approx(-155 + 10 * np.log10(2e6), abs=1e-9)
    assert config.noise_power_w == pytest.approx(6.31e-13, rel=1e-3)
    assert 10 * np.log10(config.transmit_power_w / config.noise_power_w) == pytest.approx(112.0, abs=0.05)
    assert (config.path_loss_exponent_uav_ris, config.path_loss_exponent_ris_user) == (2.0, 2.7)
    assert config.path_loss_exponent_direct == 3.6 and config.rician_factor == 3.0
    assert (config.atso_t_init, config.atso_cooling, config.atso_t_min) == (1.0, 0.95, 0.1)
    assert (config.slot_s, config.horizon, config.direct_blockage_db) == (1.0, 100, 0.0)
    assert config.reference_point == (1500.0, 1400.0, 75.0)  # centre of the flight box


def test_from_kwargs_converts_lists_and_replace_validates_and_copies() -> None:
    config = ScenarioConfig.from_kwargs(uav_area_x_m=[0.0, 10.0], ris_center_m=[1.0, 1500.0, 3.0])
    assert config.uav_area_x_m == (0.0, 10.0) and config.ris_center_m == (1.0, 1500.0, 3.0)
    changed = config.replace(n_uavs=3)
    assert changed.n_uavs == 3 and config.n_uavs == 8 and changed.uav_area_x_m == (0.0, 10.0)
    with pytest.raises(ValueError, match="n_uavs"):
        config.replace(n_uavs=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.n_uavs = 4  # type: ignore[misc]


def test_numeric_values_are_stored_as_plain_python_types() -> None:
    """Integral floats and numpy scalars are accepted and stored as int / float (the env builds on them)."""
    config = ScenarioConfig.from_kwargs(
        n_uavs=3.0,
        ris_rows=np.int64(2),
        horizon=np.int32(7),
        carrier_hz=np.float32(2.4e9),
        slot_s=1,
        ris_center_m=np.array([1500, 1500, 20]).tolist(),
    )
    assert type(config.n_uavs) is int and config.n_uavs == 3
    assert type(config.ris_rows) is int and type(config.horizon) is int
    assert type(config.carrier_hz) is float and type(config.slot_s) is float
    assert all(type(v) is float for v in config.ris_center_m)
    env = star_ris_uvaa.StarRisUvaaEnv(config)
    observation, _ = env.reset(seed=0)
    assert observation.shape == (13,) and env.action_space.shape == (12,)
    env.step(env.action_space.sample())
    assert ScenarioConfig(n_uavs=8.0) == ScenarioConfig()  # type: ignore[arg-type]
    hash(config)
