"""The compiled slot (``fast_path=True``, the default) against the numpy reference (``fast_path=False``).

Whole seeded episodes run on both paths with the same actions; every observation, reward and info
field must agree. Tolerances: float64 values to ``rtol = 1e-9`` (with ``atol = 1e-12`` in the value's
units for terms that cancel to near zero); float32 observations to ``1e-6`` (a float64 difference
of one rounding step can move a float32 value by one float32 step, ~6e-8 relative); booleans,
integers, types, dtypes and shapes exactly. Both paths must also leave the generator in the same
state, i.e. draw the same random numbers in the same order and amounts.
"""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig, StarRisUvaaEnv
from star_ris_uvaa.fast.layout import normals_per_slot

RTOL, ATOL, OBS_ATOL = 1e-9, 1e-12, 1e-6

CONFIGS: dict[str, dict[str, Any]] = {
    "defaults": {},
    "steering_none": {"steering": "none"},
    "exact_array": {"array_model": "exact"},
    "exact_array_steering_none": {"array_model": "exact", "steering": "none", "n_uavs": 3},
    "cophase": {"ris_controller": "cophase"},
    "random_controller": {"ris_controller": "random"},
    "fixed": {"ris_controller": "fixed"},
    "paper_power": {"atso_objective": "paper_power", "atso_phase_candidates": 3},
    "one_uav_odd_ris": {"n_uavs": 1, "ris_rows": 3, "ris_cols": 5},
    "odd_ris_blocked": {"n_uavs": 5, "ris_rows": 7, "ris_cols": 1, "direct_blockage_db": 10.0},
    "crowded": {
        "n_uavs": 12,
        "min_separation_m": 15.0,
        "uav_area_x_m": (1480.0, 1520.0),
        "area_constraint": "penalty",
        "separation_constraint": "penalty",
    },
    "crowded_penalties_add": {
        "n_uavs": 12,
        "min_separation_m": 15.0,
        "uav_area_x_m": (1480.0, 1520.0),
        "infeasible_reward": "add",
        "area_constraint": "penalty",
        "separation_constraint": "penalty",
    },
    "crowded_geofence": {
        "n_uavs": 12,
        "min_separation_m": 15.0,
        "uav_area_x_m": (1480.0, 1520.0),
        "area_constraint": "geofence",
        "separation_constraint": "penalty",
    },
    "held_crowd": {
        "n_uavs": 12,
        "min_separation_m": 15.0,
        "uav_area_x_m": (1480.0, 1520.0),
        "separation_constraint": "hold",
    },
}


def _flatten(info: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[prefix + key] = value
    return flat


def _episodes(fast: bool, overrides: dict[str, Any], seed: int, steps: int) -> tuple[list[Any], dict[str, Any]]:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, fast_path=fast, horizon=25, **overrides)
    actions = np.random.default_rng(seed + 1).uniform(-1.0, 1.0, (steps, *env.action_space.shape))
    observation, info = env.reset(seed=seed)
    record: list[Any] = [(observation, 0.0, info)]
    for action in actions:
        observation, reward, terminated, truncated, info = env.step(action)
        record.append((observation, reward, info))
        if terminated or truncated:
            observation, info = env.reset()
            record.append((observation, 0.0, info))
    state = env.unwrapped._simulator.rng.bit_generator.state  # type: ignore[attr-defined]
    return record, state


def _assert_same_value(key: str, fast: Any, reference: Any) -> None:
    assert type(fast) is type(reference), f"{key}: {type(fast)} vs {type(reference)}"
    if isinstance(reference, np.ndarray):
        assert fast.dtype == reference.dtype and fast.shape == reference.shape, key
        if reference.dtype.kind in "biu":
            np.testing.assert_array_equal(fast, reference, err_msg=key)
            return
    if isinstance(reference, (bool, int, np.bool_)) and not isinstance(reference, float):
        assert fast == reference, f"{key}: {fast} vs {reference}"
        return
    np.testing.assert_allclose(fast, reference, rtol=RTOL, atol=ATOL, err_msg=key)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_fast_path_matches_reference_over_seeded_episodes(name: str) -> None:
    overrides = CONFIGS[name]
    fast, fast_state = _episodes(True, overrides, seed=11, steps=60)
    reference, reference_state = _episodes(False, overrides, seed=11, steps=60)
    assert fast_state == reference_state, "the two paths drew different random numbers"
    assert len(fast) == len(reference)
    for step, ((obs_f, rew_f, info_f), (obs_r, rew_r, info_r)) in enumerate(zip(fast, reference)):
        assert obs_f.dtype == obs_r.dtype == np.float32 and obs_f.shape == obs_r.shape
        np.testing.assert_allclose(obs_f, obs_r, rtol=0.0, atol=OBS_ATOL, err_msg=f"observation, step {step}")
        assert type(rew_f) is type(rew_r)
        np.testing.assert_allclose(rew_f, rew_r, rtol=RTOL, atol=ATOL, err_msg=f"reward, step {step}")
        flat_f, flat_r = _flatten(info_f), _flatten(info_r)
        assert flat_f.keys() == flat_r.keys()
        assert list(info_f) == list(info_r), "info key order"
        for key in flat_r:
            _assert_same_value(f"{key} (step {step})", flat_f[key], flat_r[key])
    if name.startswith("crowded"):  # the penalty branches of eq. 21 were exercised, not only the feasible one
        infos = [info for _, _, info in reference if "collisions" in info]
        assert sum(int(info["collisions"].sum()) for info in infos) > 0
        assert sum(int(info["out_of_bounds"].sum()) for info in infos) > 0
        penalties = sum(float(info["reward_terms"]["out_of_bounds_penalty"].sum()) for info in infos)
        assert penalties == 0.0 if name.endswith("geofence") else penalties < 0.0
    if name == "held_crowd":  # the separation hold refused moves on both paths alike
        assert sum(int(info["separation_held"].sum()) for _, _, info in reference if "separation_held" in info) > 0


def test_reward_terms_sum_to_agent_rewards_and_reward_is_their_mean() -> None:
    env = StarRisUvaaEnv()
    env.reset(seed=3)
    for _ in range(5):
        _, reward, _, _, info = env.step(env.action_space.sample())
        total = sum(info["reward_terms"].values())
        np.testing.assert_allclose(total, info["agent_rewards"], rtol=1e-12, atol=1e-12)
        assert reward == pytest.approx(float(np.mean(info["agent_rewards"])))


def test_parallel_env_fast_path_matches_reference() -> None:
    outputs = []
    for fast in (True, False):
        env = star_ris_uvaa.parallel_env(fast_path=fast, n_uavs=3)
        env.reset(seed=5)
        action_rng = np.random.default_rng(9)
        rewards = []
        for _ in range(10):
            space = env.action_space("uav_0")
            actions = {a: action_rng.uniform(space.low, space.high) for a in env.agents}
            _, reward, _, _, _ = env.step(actions)
            rewards.append([reward[a] for a in env.possible_agents])
        outputs.append(np.array(rewards))
    np.testing.assert_allclose(outputs[0], outputs[1], rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("fast", [True, False])
def test_nan_action_raises_and_leaves_state_untouched(fast: bool) -> None:
    env = StarRisUvaaEnv(fast_path=fast, n_uavs=3)
    env.reset(seed=1)
    env.step(env.action_space.sample())
    sim = env._simulator
    before = (
        sim.positions.copy(),
        sim.previous_speed.copy(),
        sim.users.positions.copy(),
        sim.slot,
        sim.rng.bit_generator.state,
    )
    bad = np.zeros(env.action_space.shape)
    bad[5] = np.nan
    with pytest.raises(ValueError, match=r"UAV\(s\) \[1\]"):
        env.step(bad)
    with pytest.raises(ValueError, match="UAV"):
        sim.step(np.full((3, 4), np.inf))
    after = (sim.positions, sim.previous_speed, sim.users.positions, sim.slot, sim.rng.bit_generator.state)
    for old, new in zip(before[:3], after[:3]):
        np.testing.assert_array_equal(old, new)
    assert before[3:] == after[3:]


def test_seeding_reproduces_episodes_on_the_fast_path() -> None:
    runs = []
    for _ in range(2):
        env = StarRisUvaaEnv(n_uavs=4)
        env.reset(seed=42)
        action_rng = np.random.default_rng(0)
        runs.append([env.step(action_rng.uniform(-1, 1, env.action_space.shape))[4]["rate_bps"] for _ in range(8)])
    assert runs[0] == runs[1]


def test_pickled_env_continues_identically() -> None:
    env = StarRisUvaaEnv(n_uavs=4)
    env.reset(seed=8)
    env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    action = np.linspace(-1.0, 1.0, env.action_space.shape[0])
    for _ in range(3):
        a, b = env.step(action), clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]
        assert a[4]["rate_bps"] == b[4]["rate_bps"]


def test_info_arrays_are_fresh_every_step() -> None:
    """Storing an info array and stepping again must not change the stored values."""
    env = StarRisUvaaEnv(n_uavs=3)
    env.reset(seed=2)
    _, _, _, _, info = env.step(env.action_space.sample())
    kept = {k: info[k].copy() for k in ("energy_j", "agent_rewards", "uav_positions", "collisions")}
    views = {k: info[k] for k in kept}
    env.step(env.action_space.sample())
    for key, value in kept.items():
        np.testing.assert_array_equal(views[key], value)


def test_standard_normal_is_chunking_invariant() -> None:
    """The fast path draws the Gauss-Markov and fading normals in one call; that needs this property."""
    n_elements = 7
    first, second = np.random.default_rng(4), np.random.default_rng(4)
    split = np.concatenate(
        [first.standard_normal((2, 2)).ravel(), first.standard_normal((2 + 2 * n_elements, 2)).ravel()]
    )
    joint = second.standard_normal(normals_per_slot(n_elements))
    np.testing.assert_array_equal(split, joint)
    assert first.random() == second.random()


def test_fast_path_is_a_validated_config_field() -> None:
    assert ScenarioConfig().fast_path is True
    assert ScenarioConfig(fast_path=False).fast_path is False
    with pytest.raises(ValueError, match="fast_path"):
        ScenarioConfig(fast_path=1)  # type: ignore[arg-type]


def test_compiled_cophase_matches_the_numpy_controller() -> None:
    from star_ris_uvaa.ris_control import CophaseController, RisProblem, cophase_configuration, slot_configure

    controller = CophaseController()
    kernel = slot_configure(controller, fast_path=True)
    assert kernel != controller.configure, "co-phasing must declare its kernel"
    assert slot_configure(controller, fast_path=False) == controller.configure
    assert slot_configure(CophaseController(objective="paper_power"), fast_path=True) is not kernel

    rng = np.random.default_rng(12)
    for trial in range(30):
        n = int(rng.integers(1, 80))
        scale = 10.0 ** rng.uniform(-8, -4, size=2)
        cascade = (rng.standard_normal((2, n)) + 1j * rng.standard_normal((2, n))) * scale[:, None]
        if trial == 0:
            cascade[1] = 0.0  # one side without any RIS path
        direct = (rng.standard_normal(2) + 1j * rng.standard_normal(2)) * 1e-5
        problem = RisProblem(cascade, direct, float(10.0 ** rng.uniform(9, 12)), 2e6)
        fast = kernel(problem, rng)
        reference = cophase_configuration(problem)
        np.testing.assert_allclose(fast.reflection_split, reference.reflection_split, rtol=RTOL, atol=ATOL)
        for name in ("reflection_phase", "transmission_phase"):  # compared on the circle
            np.testing.assert_allclose(
                np.exp(1j * getattr(fast, name)), np.exp(1j * getattr(reference, name)), rtol=0.0, atol=1e-9
            )
        assert fast.objective == pytest.approx(reference.objective, rel=RTOL)


def test_slot_configure_keeps_subclassed_and_wrapped_controllers() -> None:
    from star_ris_uvaa.ris_control import CophaseController, RisConfiguration, RisProblem, slot_configure

    class Marked(CophaseController):
        def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
            return RisConfiguration(
                np.zeros(problem.n_elements), np.zeros(problem.n_elements), np.zeros(problem.n_elements), -1.0
            )

    problem = RisProblem(np.ones((2, 3), dtype=complex), np.ones(2, dtype=complex), 1.0, 1.0)
    assert slot_configure(Marked(), fast_path=True)(problem, np.random.default_rng(0)).objective == -1.0
    instance = CophaseController()
    instance.configure = Marked().configure  # type: ignore[method-assign]
    assert slot_configure(instance, fast_path=True)(problem, np.random.default_rng(0)).objective == -1.0

    class Renamed(CophaseController):  # configure untouched: the kernel still belongs to it
        name = "renamed"

    assert slot_configure(Renamed(), fast_path=True) is slot_configure(CophaseController(), fast_path=True)


def test_infeasible_reward_add_keeps_eta_and_adds_the_penalties() -> None:
    """With ``infeasible_reward="add"`` an out-of-bounds UAV earns the rate and energy terms plus the penalty."""
    rewards = {}
    for mode in ("replace", "add"):
        env = StarRisUvaaEnv(n_uavs=2, infeasible_reward=mode, horizon=4, area_constraint="penalty")
        env.reset(seed=3)
        action = np.zeros(env.action_space.shape)
        action[0::4] = 1.0  # full excitation
        action[1::4] = 1.0  # full speed: 20 m/s ...
        action[2::4] = 0.5  # ... heading +y, through the y wall within a few slots
        infos = [env.step(action)[-1] for _ in range(4)]
        oob = [info for info in infos if info["out_of_bounds"].any()]
        assert oob, "the test needs an out-of-bounds slot"
        rewards[mode] = oob[-1]
    replace, add = rewards["replace"], rewards["add"]
    flagged = replace["out_of_bounds"]
    np.testing.assert_array_equal(replace["reward_terms"]["rate"][flagged], 0.0)
    expected_rate = add["rate_bps"] / 1e6
    np.testing.assert_allclose(add["reward_terms"]["rate"], expected_rate, rtol=1e-12)
    assert np.all(add["reward_terms"]["out_of_bounds_penalty"][add["out_of_bounds"]] < 0.0)


@pytest.mark.parametrize("fast", [True, False], ids=["fast", "reference"])
def test_geofence_flies_the_same_clipped_moves_without_the_penalty(fast: bool) -> None:
    """``area_constraint="geofence"``: the same positions, rates, energies and clipped-move flags as eq. 21's
    penalty mode, but the clipped UAVs keep their whole first-case reward (the "add" reward less its
    out-of-bounds penalty)."""
    infos: dict[str, list[dict[str, Any]]] = {}
    for name, overrides in {
        "penalty": {"area_constraint": "penalty"},
        "add": {"infeasible_reward": "add", "area_constraint": "penalty"},
        "geofence": {},  # the default
    }.items():
        env = StarRisUvaaEnv(n_uavs=3, horizon=6, fast_path=fast, **overrides)
        env.reset(seed=5)
        action = np.zeros(env.action_space.shape)
        action[0::4] = 1.0  # full excitation
        action[2::4] = 1.0  # v_y = v_max: through the y wall within a few slots
        action[3::4] = -1.0  # full descent: through the floor too
        infos[name] = [env.step(action)[-1] for _ in range(6)]
    flagged = np.array([info["out_of_bounds"] for info in infos["penalty"]])
    assert flagged.sum() >= 6, "the test needs out-of-bounds UAV-slots"
    for penalty, add, geofence in zip(infos["penalty"], infos["add"], infos["geofence"], strict=True):
        np.testing.assert_array_equal(geofence["uav_positions"], penalty["uav_positions"])
        np.testing.assert_allclose(geofence["rate_bps"], penalty["rate_bps"], rtol=1e-12)
        np.testing.assert_allclose(geofence["energy_j"], penalty["energy_j"], rtol=1e-12)
        np.testing.assert_array_equal(geofence["out_of_bounds"], penalty["out_of_bounds"])
        np.testing.assert_array_equal(geofence["reward_terms"]["out_of_bounds_penalty"], 0.0)
        expected = add["agent_rewards"] - add["reward_terms"]["out_of_bounds_penalty"]
        np.testing.assert_allclose(geofence["agent_rewards"], expected, rtol=1e-12, atol=1e-12)
    assert (infos["geofence"][-1]["agent_rewards"] > infos["penalty"][-1]["agent_rewards"]).all()


def test_area_constraint_rejects_an_unknown_mode() -> None:
    with pytest.raises(ValueError, match="area_constraint"):
        StarRisUvaaEnv(area_constraint="bounce")


@pytest.mark.parametrize("fast", [True, False], ids=["fast", "reference"])
def test_atso_runs_its_kernel_only_on_the_fast_path(monkeypatch: pytest.MonkeyPatch, fast: bool) -> None:
    from star_ris_uvaa.ris_control import atso

    calls = {"kernel": 0, "reference": 0}

    def counted(name: str, sweep: Any) -> Any:
        def wrapper(*args: Any) -> tuple[float, float]:
            calls[name] += 1
            return sweep(*args)  # type: ignore[no-any-return]

        return wrapper

    monkeypatch.setattr(atso, "atso_sweep", counted("kernel", atso.atso_sweep))
    monkeypatch.setattr(atso, "atso_sweep_reference", counted("reference", atso.atso_sweep_reference))
    env = StarRisUvaaEnv(fast_path=fast, n_uavs=2, ris_rows=2, ris_cols=2, ris_controller="atso")
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert calls == ({"kernel": 3, "reference": 0} if fast else {"kernel": 0, "reference": 3})


def test_a_controller_without_a_kernel_runs_its_configure_on_the_fast_path() -> None:
    from star_ris_uvaa.ris_control import (
        FixedController,
        RisConfiguration,
        RisProblem,
        register_controller,
        unregister_controller,
    )

    class Counting:
        """A user's controller: ``name``, ``reset`` and ``configure`` only (no ``kernel``)."""

        name = "counting"

        def __init__(self) -> None:
            self.calls = 0
            self.inner = FixedController(split=0.3)

        def reset(self, n_elements: int, rng: np.random.Generator) -> None:
            self.inner.reset(n_elements, rng)

        def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
            self.calls += 1
            return self.inner.configure(problem, rng)

    register_controller("counting_test", lambda config: Counting(), overwrite=True)
    try:
        records = {}
        for fast in (True, False):
            env = StarRisUvaaEnv(fast_path=fast, n_uavs=2, ris_rows=2, ris_cols=2, ris_controller="counting_test")
            env.reset(seed=4)
            infos = [env.step(np.full(env.action_space.shape, 0.2, dtype=np.float32))[-1] for _ in range(4)]
            assert env._simulator.controller.calls == 4  # type: ignore[attr-defined]
            records[fast] = infos
        for fast_info, reference_info in zip(records[True], records[False]):
            assert fast_info["ris_reflection_split_mean"] == pytest.approx(0.3, rel=1e-12)
            _assert_same_value("rate_bps", fast_info["rate_bps"], reference_info["rate_bps"])
    finally:
        unregister_controller("counting_test")


def test_fast_layouts_are_generated_from_their_fields() -> None:
    from star_ris_uvaa.fast import layout
    from star_ris_uvaa.reward import TERM_NAMES

    blocks = (
        (layout.PARAM_FIELDS, layout.N_PARAMS),
        (layout.ROW_FIELDS, layout.N_ROWS),
        (layout.USER_FIELDS, layout.N_USER),
    )
    for fields, total in blocks:
        index = 0
        for name, size in fields:
            assert getattr(layout, name) == index, name
            index += size
        assert index == total
    assert len(TERM_NAMES) == layout.ROW_TOTAL - layout.ROW_TERMS
    fields = (("A", 1), ("B", 3))
    np.testing.assert_array_equal(layout.pack(fields, {"A": 2.0, "B": [3, 4, 5]}), [2.0, 3.0, 4.0, 5.0])
    with pytest.raises(ValueError, match="takes 3"):
        layout.pack(fields, {"A": 2.0, "B": [3, 4]})
    with pytest.raises(ValueError, match="'B'"):
        layout.pack(fields, {"A": 2.0})
    with pytest.raises(ValueError, match="unique"):
        layout.field_offsets((("A", 1), ("A", 2)))
