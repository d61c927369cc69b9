"""The simulator under a demanding user: any config and any action give a clear error or finite outputs.

Property-based (hypothesis): configs mix in-range, boundary, out-of-range, extreme (``1e308``, ``1e-320``,
``10**400``, NaN, inf) and wrongly typed values (strings, None, numpy arrays, complex numbers) for every
kind of field; actions mix finite values of any size with NaN, inf and complex entries. Either the config
or action is refused with a ``ValueError`` that names a field it set (or the action), or every number the
env returns is finite, on the compiled and on the reference path. Plus the singular geometry of the issue
(a user right below a ground-level STAR-RIS), the horizon, seeds, and a slow RSS soak.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import os
import resource
import warnings
from collections.abc import Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig, StarRisUvaaEnv

FIELDS = {spec.name: spec for spec in dataclasses.fields(ScenarioConfig)}
#: Small, cheap base scenario the fuzz overrides (kept small: a slot must run in milliseconds).
BASE: dict[str, Any] = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 4}
#: Fields whose large in-range values only cost time (elements, candidates, UAVs): fuzzed with small values.
COSTLY = {"n_uavs": 4, "ris_rows": 4, "ris_cols": 4, "atso_amplitude_candidates": 7, "atso_phase_candidates": 7}
#: Fuzz examples per test; ``HMCD_FUZZ_EXAMPLES`` raises it for a long run (docs/reliability.md).
EXAMPLES = int(os.environ.get("HMCD_FUZZ_EXAMPLES", "150"))

EXTREMES = [0.0, -0.0, 1e-320, -1e-320, 1e-300, 1e308, -1e308, math.inf, -math.inf, math.nan, 10**400, -(10**400)]
WRONG_TYPES = ["1", None, np.array([1.0, 2.0]), np.array("ris"), 1 + 2j, [1.0], True]


def _number(spec: dataclasses.Field) -> st.SearchStrategy[Any]:
    meta = spec.metadata
    low, high = meta.get("low"), meta.get("high")
    cap = COSTLY.get(spec.name)
    if cap is not None:
        high = cap
    if meta.get("integer"):
        inside = st.integers(int(low if low is not None else -(10**6)), int(high if high is not None else 10**6))
        around = st.integers(-(10**9), 10**9)
        return st.one_of(inside, inside.map(np.int64), around.filter(lambda v: cap is None or v <= cap))
    inside_float = st.floats(
        low if low is not None else -1e300, high if high is not None else 1e300, allow_nan=False, allow_infinity=False
    )
    boundary = st.sampled_from([v for v in (low, high) if v is not None] or [0.0])
    return st.one_of(inside_float, boundary, st.floats(allow_nan=True, allow_infinity=True))


def _value(spec: dataclasses.Field) -> st.SearchStrategy[Any]:
    """Any value for one field: mostly plausible, often extreme or of the wrong type."""
    meta = spec.metadata
    anything = st.sampled_from(EXTREMES + WRONG_TYPES)
    if meta.get("boolean"):
        plausible: st.SearchStrategy[Any] = st.sampled_from([True, False, np.bool_(True)])
    elif "choices" in meta:
        plausible = st.sampled_from([*meta["choices"], np.str_(meta["choices"][0]), meta["choices"][0].upper()])
    elif meta.get("interval") or meta.get("vector"):
        item = st.one_of(_number(spec), st.sampled_from(EXTREMES))
        size = 2 if meta.get("interval") else 3
        plausible = st.lists(item, min_size=size, max_size=size).map(tuple)
        if meta.get("interval"):  # sorted pairs reach the checks past "low < high" more often
            plausible = st.one_of(plausible, plausible.map(lambda v: tuple(sorted(v))))
    else:
        plausible = _number(spec)
    return st.one_of(plausible, plausible, plausible, plausible, plausible, anything)


@st.composite
def overrides(draw: st.DrawFn) -> dict[str, Any]:
    names = draw(st.lists(st.sampled_from(sorted(FIELDS)), min_size=1, max_size=4, unique=True))
    return {name: draw(_value(FIELDS[name])) for name in names}


#: Finite action entries of any size (out-of-range ones are clipped); the last step may be poisoned.
ACTION_VALUES = st.one_of(
    st.floats(-1.0, 1.0),
    st.floats(-2.0, 2.0),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([1e308, -1e308, 1e-320, -0.0]),
)
POISONS = st.sampled_from([None, None, None, None, math.nan, math.inf, -math.inf, 1j])


def _finite_numbers(value: Any, where: str = "") -> Iterator[tuple[str, float]]:
    """Every number inside an env output (arrays, dicts, scalars), with where it sits."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _finite_numbers(item, f"{where}[{key!r}]")
    elif isinstance(value, (bool, np.bool_, str)):
        return
    else:
        array = np.asarray(value, dtype=float)
        for index, number in np.ndenumerate(array):
            yield f"{where}{list(index) if index else ''}", float(number)


def _assert_finite(**outputs: Any) -> None:
    bad = [(where, v) for name, value in outputs.items() for where, v in _finite_numbers(value, name)]
    bad = [(where, v) for where, v in bad if not math.isfinite(v)]
    assert not bad, f"non-finite outputs: {bad[:5]}"


def _clear_error(error: Exception, names: list[str]) -> None:
    message = str(error)
    assert isinstance(error, ValueError), f"{type(error).__name__}: {message}"
    assert any(name in message for name in names), f"the error names none of {names}: {message}"


def run_fuzz_case(kwargs: dict[str, Any], actions: list[list[float]], poison: Any = None, seed: Any = None) -> str:
    """One fuzz case: ``"config refused"``, ``"action refused"`` or ``"finite"`` (else an AssertionError).

    :param kwargs: config overrides (on :data:`BASE`).
    :param actions: one joint action per step (resized to the action size); out-of-range values are clipped.
    :param poison: None, or a NaN / inf / ``1j`` added to the last step's action, which must be refused.
    :param seed: the reset seed; default a numpy integer (Gymnasium's rules accept one).
    """
    config_kwargs = {**BASE, **kwargs}
    try:
        config = ScenarioConfig.from_kwargs(**config_kwargs)
    except Exception as error:
        _clear_error(error, list(kwargs))
        return "config refused"
    outcome = "finite"
    for fast in (True, False):
        try:
            env = StarRisUvaaEnv(config.replace(fast_path=fast))
            observation, info = env.reset(seed=np.int64(7) if seed is None else seed)
        except Exception as error:  # e.g. UAVs that cannot be placed with min_separation_m
            _clear_error(error, list(kwargs))
            return "config refused"
        _assert_finite(observation=observation, info=info)
        size = env.action_space.shape[0]
        steps = min(config.horizon, len(actions))
        for step in range(steps):
            action: Any = np.resize(np.asarray(actions[step], dtype=float), size)
            if poison is not None and step == steps - 1:
                action = action.astype(complex if isinstance(poison, complex) else float)
                action[-1] = action[-1] + poison
            try:
                observation, reward, _, _, info = env.step(action)
            except ValueError as error:
                assert poison is not None and step == steps - 1, f"a finite real action was refused: {error}"
                _clear_error(error, ["action"])
                outcome = "action refused"
                break
            assert poison is None or step < steps - 1, f"a poisoned action ({poison}) was accepted"
            _assert_finite(observation=observation, reward=reward, info=info)
        else:
            if steps == config.horizon:
                with pytest.raises(RuntimeError, match="horizon"):
                    env.step(np.zeros(size))
    return outcome


def test_fuzz_config_and_actions_give_a_clear_error_or_finite_outputs() -> None:
    """Prints the outcome counts (run with ``-s``; docs/reliability.md quotes them)."""
    outcomes: collections.Counter[str] = collections.Counter()

    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
    @given(
        kwargs=overrides(),
        actions=st.lists(st.lists(ACTION_VALUES, min_size=1, max_size=8), min_size=1, max_size=4),
        poison=POISONS,
    )
    def case(kwargs: dict[str, Any], actions: list[list[float]], poison: Any) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("error", np.exceptions.ComplexWarning)  # no silent drop of imaginary parts
            outcomes[run_fuzz_case(kwargs, actions, poison)] += 1

    case()
    print(f"fuzz: {sum(outcomes.values())} cases, all handled cleanly: {dict(outcomes)}")
    assert outcomes["finite"] > 0 and outcomes["config refused"] > 0


@pytest.mark.parametrize("fast", [True, False], ids=["fast", "reference"])
def test_user_right_below_a_ground_level_ris_gives_finite_outputs(fast: bool) -> None:
    """The issue's singular geometry: zero RIS-user distance (and a zero-length direction)."""
    env = StarRisUvaaEnv(
        **BASE | {"horizon": 100},
        fast_path=fast,
        ris_center_m=(1500.0, 1500.0, 0.0),
        user_k_area_x_m=(1500.0, 1501.0),
        user_k_area_y_m=(1499.0, 1500.0),
        user_mean_speed_mps=50.0,
    )
    env.reset(seed=0)
    env.action_space.seed(0)
    below = 0
    for _ in range(100):
        observation, reward, _, _, info = env.step(env.action_space.sample())
        below += bool(np.all(info["user_positions"][0] == (1500.0, 1500.0)))
        _assert_finite(observation=observation, reward=reward, info=info)
    assert below > 10  # the singular position is really visited


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"rate_weight": 1e308}, "rate_weight"),
        ({"uav_area_x_m": (-1e308, 1e308)}, "uav_area_x_m"),
        ({"energy_scale_j": 1e-320}, "energy_scale_j"),
        ({"rate_weight": 10**400}, "rate_weight"),
        ({"steering": np.array(["ris", "none"])}, "steering"),
        ({"steering": np.array("ris")}, "steering"),
        ({"ris_controller": 3}, "ris_controller"),
        ({"user_k_area_x_m": (1500.0, 1500.0000001)}, "user_k_area_x_m"),
    ],
)
def test_extreme_config_values_are_refused_naming_the_field(kwargs: dict[str, Any], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        ScenarioConfig.from_kwargs(**kwargs)
    with pytest.raises(ValueError, match=field):
        gymnasium.make(star_ris_uvaa.ENV_ID, **kwargs)


def test_complex_and_non_numeric_actions_are_refused() -> None:
    env = StarRisUvaaEnv(**BASE)
    env.reset(seed=0)
    parallel = star_ris_uvaa.parallel_env(**BASE)
    parallel.reset(seed=0)
    for bad in (np.zeros(8) + 1j, np.array(["0.5"] * 8), np.array([None] * 8)):
        with pytest.raises(ValueError, match="action must hold real numbers"):
            env.step(bad)
        with pytest.raises(ValueError, match="action of uav_0 must hold real numbers"):
            parallel.step({agent: bad[:4] for agent in parallel.agents})
    assert env._simulator.slot == 0 and parallel.simulator.slot == 0  # nothing advanced


def test_centralised_env_refuses_to_step_past_the_horizon() -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **BASE)
    env.reset(seed=0)
    truncated = [env.step(env.action_space.sample())[3] for _ in range(BASE["horizon"])]
    assert truncated == [False] * (BASE["horizon"] - 1) + [True]
    with pytest.raises(RuntimeError, match=r"after the episode ended .*horizon=4.*reset\(\)"):
        env.step(env.action_space.sample())
    env.reset()
    env.step(env.action_space.sample())  # a reset starts a new episode


@pytest.mark.parametrize("seed", [np.int64(3), np.uint8(3), np.int32(3), 3])
def test_numpy_integer_seeds_are_accepted_by_gymnasium_make_and_both_envs(seed: Any) -> None:
    expected, _ = StarRisUvaaEnv(**BASE).reset(seed=3)
    observation, _ = gymnasium.make(star_ris_uvaa.ENV_ID, **BASE).reset(seed=seed)
    np.testing.assert_array_equal(observation, expected)
    observations, _ = star_ris_uvaa.parallel_env(**BASE).reset(seed=seed)
    np.testing.assert_array_equal(observations["uav_0"], expected)


@pytest.mark.parametrize("seed", [-1, 3.0, "3", True, np.float64(3.0)])
def test_bad_seeds_are_refused_with_a_clear_message(seed: Any) -> None:
    for env in (gymnasium.make(star_ris_uvaa.ENV_ID, **BASE), star_ris_uvaa.parallel_env(**BASE)):
        with pytest.raises(ValueError, match="seed must be None or a non-negative integer"):
            env.reset(seed=seed)


def _rss_mib() -> float:
    """Resident set size now (MiB), from /proc (Linux), else the peak from getrusage."""
    try:
        with open("/proc/self/statm") as handle:
            return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:  # pragma: no cover - not Linux
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def soak(steps: int, horizon: int = 100) -> tuple[float, float]:
    """RSS (MiB) after the first 10,000 steps and after ``steps`` env steps (episodes of ``horizon``)."""
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **BASE | {"horizon": horizon})
    env.reset(seed=0)
    env.action_space.seed(0)
    warm = 0.0
    for step in range(1, steps + 1):
        _, _, _, truncated, _ = env.step(env.action_space.sample())
        if truncated:
            env.reset()
        if step == min(10_000, steps):
            warm = _rss_mib()
    return warm, _rss_mib()


@pytest.mark.slow
def test_soak_100k_steps_keeps_rss_flat() -> None:
    warm, end = soak(100_000)
    assert end - warm < 20.0, f"RSS grew from {warm:.1f} to {end:.1f} MiB over 90,000 steps"
