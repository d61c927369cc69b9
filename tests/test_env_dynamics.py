"""Behaviour of one slot in the envs: info, rewards (eq. 21), energy (eq. 15), area and collision
constraints (17c-17f), action validation and clipping. Every test runs on both the compiled fast path
and the numpy reference path."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig

PATHS = pytest.mark.parametrize("fast_path", [True, False], ids=["fast", "reference"])
TERMS = {"rate", "energy", "ris_proximity", "boundary", "out_of_bounds_penalty", "collision_penalty"}
INFO_KEYS = {
    "rate_bps",
    "rate_k_bps",
    "rate_j_bps",
    "energy_j",
    "agent_rewards",
    "reward_terms",
    "collisions",
    "out_of_bounds",
    "separation_held",
    "qos_met",
    "ris_objective",
    "uav_positions",
    "user_positions",
    "slot",
    "constraints",
}


def propulsion_power(v: float, c: ScenarioConfig) -> float:
    """Eq. 14 from the config's rotor fields, written out."""
    p_b = (
        c.profile_drag_coefficient
        / 8
        * c.air_density_kg_m3
        * c.rotor_solidity
        * c.rotor_disc_area_m2
        * c.blade_angular_velocity_rad_s**3
        * c.rotor_radius_m**3
    )
    p_i = (
        (1 + c.induced_power_correction)
        * c.aircraft_weight_n**1.5
        / math.sqrt(2 * c.air_density_kg_m3 * c.rotor_disc_area_m2)
    )
    v0 = c.rotor_induced_velocity_mps
    return (
        p_b * (1 + 3 * v**2 / c.rotor_tip_speed_mps**2)
        + p_i * math.sqrt(math.sqrt(1 + v**4 / (4 * v0**4)) - v**2 / (2 * v0**2))
        + 0.5 * c.fuselage_drag_ratio * c.air_density_kg_m3 * c.rotor_solidity * c.rotor_disc_area_m2 * v**3
    )


def area(c: ScenarioConfig) -> tuple[np.ndarray, np.ndarray]:
    return (
        np.array([c.uav_area_x_m[0], c.uav_area_y_m[0], c.uav_altitude_m[0]]),
        np.array([c.uav_area_x_m[1], c.uav_area_y_m[1], c.uav_altitude_m[1]]),
    )


def epsilon(c: ScenarioConfig, slot: int) -> float:
    """eps_i = eps + (1 - eps) min(t / t_max, 1) of eq. 21; t = slot index 1 .. L, t_max = horizon unless set."""
    t_max = c.penalty_ramp_slots or c.horizon
    return c.penalty_epsilon + (1 - c.penalty_epsilon) * min(slot / t_max, 1.0)


def physical_to_normalised(env: star_ris_uvaa.StarRisUvaaEnv, physical: np.ndarray) -> np.ndarray:
    low, high = env.parallel_env.action_space("uav_0").low, env.parallel_env.action_space("uav_0").high
    return (2 * (np.asarray(physical) - low) / (high - low) - 1).reshape(-1)


Step = tuple[np.ndarray, np.ndarray, float, dict[str, Any]]


def random_episode(
    fast_path: bool, steps: int = 30, seed: int = 0, **overrides: Any
) -> tuple[ScenarioConfig, dict[str, Any], list[Step]]:
    """Actions uniform in [-1.3, 1.3] (some out of range, many UAVs pushing at the walls)."""
    env = star_ris_uvaa.StarRisUvaaEnv(
        fast_path=fast_path, **{"n_uavs": 4, "ris_rows": 2, "ris_cols": 3, "horizon": 40, **overrides}
    )
    _, reset_info = env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1.3, 1.3, (steps, *env.action_space.shape))
    out = []
    for action in actions:
        observation, reward, _, _, info = env.step(action)
        out.append((env.to_physical(action), observation, reward, info))
    return env.config, reset_info, out


VARIANTS = pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"slot_s": 0.5, "steering": "none", "direct_blockage_db": 10.0},
        {"ris_controller": "cophase"},
        {
            "atso_objective": "paper_power",
            "min_horizontal_speed_mps": 2.0,
            "penalty_ramp_slots": 3,
            "area_constraint": "penalty",
        },
    ],
    ids=["defaults", "half-second-unsteered-blocked", "cophase", "paper-power-penalty"],
)


@PATHS
@VARIANTS
def test_info_of_every_step(fast_path: bool, overrides: dict[str, Any]) -> None:
    config, _, steps = random_episode(fast_path, **overrides)
    low, high = area(config)
    for index, (_, _, reward, info) in enumerate(steps):
        assert set(info) >= INFO_KEYS
        assert info["slot"] == index + 1
        for key in ("rate_bps", "rate_k_bps", "rate_j_bps", "ris_objective"):
            assert isinstance(info[key], float) and info[key] >= 0
        assert info["rate_bps"] == pytest.approx(info["rate_k_bps"] + info["rate_j_bps"], rel=1e-12)
        if config.atso_objective == "sum_rate":  # the controller's objective is the slot's own rate
            assert info["ris_objective"] == pytest.approx(info["rate_bps"], rel=1e-9)
        for key, dtype in (
            ("energy_j", np.floating),
            ("agent_rewards", np.floating),
            ("collisions", np.integer),
            ("out_of_bounds", np.bool_),
        ):
            assert info[key].shape == (4,) and np.issubdtype(info[key].dtype, dtype), key
        assert set(info["reward_terms"]) == TERMS
        total = sum(info["reward_terms"].values())
        np.testing.assert_allclose(total, info["agent_rewards"], rtol=1e-12, atol=1e-12)
        assert isinstance(reward, float) and reward == pytest.approx(float(np.mean(info["agent_rewards"])), rel=1e-12)
        qos_k = info["rate_k_bps"] >= config.qos_min_rate_k_bps
        qos_j = info["rate_j_bps"] >= config.qos_min_rate_j_bps
        assert info["qos_met"] == (qos_k and qos_j)
        constraints = info["constraints"]
        assert constraints["qos_k_17g"] == qos_k and constraints["qos_j_17h"] == qos_j
        # 17c-17e as eq. 21 counts it: broken by a clipped move under the penalty, held by the geofence
        geofence = config.area_constraint == "geofence"
        assert constraints["area_17c_17e"] == (geofence or not info["out_of_bounds"].any())
        assert constraints["separation_17f"] == (not info["collisions"].any())
        assert constraints["excitation_17b"] and constraints["ris_phases_17i"] and constraints["ris_split_17j_17k"]
        assert np.all((info["uav_positions"] >= low) & (info["uav_positions"] <= high))
        users = info["user_positions"]
        for user, (xs, ys) in zip(
            users, ((config.user_k_area_x_m, config.user_k_area_y_m), (config.user_j_area_x_m, config.user_j_area_y_m))
        ):
            assert xs[0] <= user[0] <= xs[1] and ys[0] <= user[1] <= ys[1]
    assert any(info["out_of_bounds"].any() for _, _, _, info in steps)  # the episode does push at the walls


@PATHS
def test_observation_is_the_normalised_state_of_eq18(fast_path: bool) -> None:
    config, _, steps = random_episode(fast_path, steps=10)
    low, high = area(config)
    regions = np.array(
        [[config.user_k_area_x_m, config.user_k_area_y_m], [config.user_j_area_x_m, config.user_j_area_y_m]]
    )
    for _, observation, _, info in steps:
        assert observation.shape == (3 * 4 + 4,) and observation.dtype == np.float32
        assert np.all(np.abs(observation) <= 1.0)
        uavs = low + (observation[:12].reshape(4, 3) + 1) / 2 * (high - low)
        np.testing.assert_allclose(uavs, info["uav_positions"], atol=1e-3)
        users = regions[:, :, 0] + (observation[12:].reshape(2, 2) + 1) / 2 * (regions[:, :, 1] - regions[:, :, 0])
        np.testing.assert_allclose(users, info["user_positions"], atol=1e-3)


@PATHS
@VARIANTS
def test_energy_follows_eq15_along_the_trajectory(fast_path: bool, overrides: dict[str, Any]) -> None:
    config, reset_info, steps = random_episode(fast_path, **overrides)
    previous_position, previous_speed = reset_info["uav_positions"], np.zeros(4)
    m, g, dt = config.uav_mass_kg, 9.81, config.slot_s
    for _, _, _, info in steps:
        moved = info["uav_positions"] - previous_position  # the actual (clipped) move
        for u in range(4):
            horizontal = math.hypot(moved[u, 0], moved[u, 1]) / dt
            speed = float(np.linalg.norm(moved[u])) / dt
            expected = (
                propulsion_power(horizontal, config) * dt
                + 0.5 * m * (speed**2 - previous_speed[u] ** 2)
                + m * g * moved[u, 2]
            )
            assert info["energy_j"][u] == pytest.approx(expected, rel=1e-9, abs=1e-9)
            previous_speed[u] = speed
        previous_position = info["uav_positions"]


@PATHS
@pytest.mark.parametrize(("slot_s", "area_constraint"), [(1.0, "geofence"), (0.5, "geofence"), (1.0, "penalty")])
def test_reward_terms_of_eq21_by_hand(fast_path: bool, slot_s: float, area_constraint: str) -> None:
    """Eq. 21 term by term; a clipped move (``O_m``) makes the UAV infeasible only with ``"penalty"``."""
    weights: dict[str, Any] = {
        "area_constraint": area_constraint,
        "rate_weight": 2.0,
        "energy_weight": 0.5,
        "rate_scale_bps": 2e6,
        "energy_scale_j": 100.0,
        "proximity_weight": 0.3,
        "boundary_weight": 0.4,
        "penalty_epsilon": 0.2,
        "penalty_ramp_slots": 10,
        "slot_s": slot_s,
    }
    config, reset_info, steps = random_episode(fast_path, seed=3, **weights)
    low, high = area(config)
    ris = np.array(config.ris_center_m)
    xi = (low + high) / 2
    half_diagonal = 0.5 * float(np.linalg.norm(high - low))
    previous = reset_info["uav_positions"]
    seen_feasible = seen_infeasible = seen_clipped_feasible = False
    for _, _, _, info in steps:
        terms, positions = info["reward_terms"], info["uav_positions"]
        eps = epsilon(config, info["slot"])
        for u in range(4):
            oob = bool(info["out_of_bounds"][u]) and area_constraint == "penalty"
            collisions = int(info["collisions"][u])
            if not oob and collisions == 0:
                seen_feasible = True
                seen_clipped_feasible |= bool(info["out_of_bounds"][u])
                z = positions[u] - previous[u]
                q = ris - positions[u]
                cosine = float(q @ z / (np.linalg.norm(q) * np.linalg.norm(z))) if np.linalg.norm(z) > 0 else 0.0
                assert terms["rate"][u] == pytest.approx(2.0 * info["rate_bps"] / 2e6, rel=1e-12)
                assert terms["energy"][u] == pytest.approx(-0.5 * info["energy_j"][u] / 100.0, rel=1e-12)
                assert terms["ris_proximity"][u] == pytest.approx(0.3 * cosine, rel=1e-9, abs=1e-12)
                assert terms["boundary"][u] == pytest.approx(
                    -0.4 * np.linalg.norm(xi - positions[u]) / half_diagonal, rel=1e-9
                )
                assert terms["out_of_bounds_penalty"][u] == 0 and terms["collision_penalty"][u] == 0
            else:
                seen_infeasible = True
                for name in ("rate", "energy", "ris_proximity", "boundary"):
                    assert terms[name][u] == 0.0
                assert info["agent_rewards"][u] == pytest.approx(-(eps * oob + eps * collisions), rel=1e-12)
        previous = positions
    assert seen_feasible and (seen_infeasible if area_constraint == "penalty" else seen_clipped_feasible)


@PATHS
@pytest.mark.parametrize("area_constraint", ["penalty", "geofence"])
def test_uavs_are_clipped_to_the_area_flagged_and_penalised_when_leaving(fast_path: bool, area_constraint: str) -> None:
    """Both modes clip and flag a move leaving the box; only ``"penalty"`` replaces its reward by ``-eps_1``."""
    env = star_ris_uvaa.parallel_env(
        fast_path=fast_path,
        n_uavs=3,
        ris_rows=2,
        ris_cols=3,
        horizon=20,
        area_constraint=area_constraint,
        separation_constraint="penalty",  # the three fly together into the corner
        horizontal_action="polar",  # the physical (speed, heading) of eq. 19
    )
    config = env.config
    low, high = area(config)
    _, infos = env.reset(seed=5)
    position = infos["uav_0"]["uav_positions"]
    action = np.array([1.0, 20.0, math.pi / 4, 5.0])  # full speed north-east, climbing
    for _ in range(12):
        _, rewards, _, _, infos = env.step({a: action for a in env.agents})
        info = infos["uav_0"]
        intended = position + np.array([20 * math.cos(math.pi / 4), 20 * math.sin(math.pi / 4), 5.0])
        leaving = np.any((intended < low) | (intended > high), axis=1)
        np.testing.assert_array_equal(info["out_of_bounds"], leaving)
        np.testing.assert_allclose(info["uav_positions"], np.clip(intended, low, high), atol=1e-9)
        eps = epsilon(config, info["slot"])
        for u in np.flatnonzero(leaving & (info["collisions"] == 0)):
            if area_constraint == "penalty":
                assert rewards[f"uav_{u}"] == pytest.approx(-eps, rel=1e-12)
                assert info["reward_terms"]["out_of_bounds_penalty"][u] == pytest.approx(-eps, rel=1e-12)
            else:
                assert info["reward_terms"]["out_of_bounds_penalty"][u] == 0.0
                assert info["reward_terms"]["rate"][u] > 0.0
        position = info["uav_positions"]
    # After 12 slots every UAV sits in the north-east top corner and is still flagged for pushing on.
    np.testing.assert_allclose(position, np.tile(high, (3, 1)), atol=1e-9)
    assert info["out_of_bounds"].all() and info["constraints"]["area_17c_17e"] == (area_constraint == "geofence")


def _move_towards(position: np.ndarray, target: np.ndarray, config: ScenarioConfig) -> np.ndarray:
    """The physical action that moves as far as allowed from ``position`` toward ``target`` in one slot."""
    delta = target - position
    horizontal = math.hypot(delta[0], delta[1])
    speed = min(horizontal / config.slot_s, config.max_horizontal_speed_mps)
    climb = float(np.clip(delta[2] / config.slot_s, -config.max_vertical_speed_mps, config.max_vertical_speed_mps))
    return np.array([1.0, speed, math.atan2(delta[1], delta[0]), climb])


@PATHS
def test_collisions_below_dmin_are_flagged_and_penalised_with_growing_weights(fast_path: bool) -> None:
    env = star_ris_uvaa.parallel_env(
        fast_path=fast_path,
        n_uavs=3,
        ris_rows=2,
        ris_cols=3,
        horizon=30,
        penalty_epsilon=0.3,
        penalty_ramp_slots=6,
        separation_constraint="penalty",
        horizontal_action="polar",  # _move_towards gives eq. 19's (speed, heading)
    )
    config = env.config
    _, infos = env.reset(seed=8)
    positions = infos["uav_0"]["uav_positions"]
    hover = np.array([1.0, 0.0, 0.0, 0.0])
    weights = []
    for offset in [None] * 12 + [np.array([0.6, 0.0, 0.0])] * 2 + [np.array([0.4, 0.0, 0.0])] * 6:
        target = positions[0] + (np.zeros(3) if offset is None else offset)
        actions = {"uav_0": hover, "uav_1": _move_towards(positions[1], target, config), "uav_2": hover}
        _, rewards, _, _, infos = env.step(actions)
        info = infos["uav_0"]
        positions = info["uav_positions"]
        distances = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
        expected = ((distances < config.min_separation_m) & ~np.eye(3, dtype=bool)).sum(axis=1)
        np.testing.assert_array_equal(info["collisions"], expected)
        eps = epsilon(config, info["slot"])
        np.testing.assert_allclose(info["reward_terms"]["collision_penalty"], -eps * expected, rtol=1e-12)
        if expected[0]:
            weights.append(-rewards["uav_0"])
            assert not info["constraints"]["separation_17f"]
            assert rewards["uav_0"] == pytest.approx(-eps, rel=1e-12) and rewards["uav_2"] > -eps
        if offset is not None and offset[0] == 0.6:
            assert distances[0, 1] == pytest.approx(0.6, abs=1e-9) and not info["collisions"].any()
    # Flagged while closer than D_min = 0.5 (on top, then 0.4 m apart), and the weights grow to 1.
    assert distances[0, 1] == pytest.approx(0.4, abs=1e-9) and len(weights) >= 8
    assert np.all(np.diff(weights) >= 0) and weights[-1] == pytest.approx(1.0)
    assert weights[0] < 1.0


@PATHS
def test_the_separation_hold_stops_a_uav_short_of_a_collision_and_bills_it_as_hovering(fast_path: bool) -> None:
    """With ``separation_constraint="hold"`` UAV 1 flies toward UAV 0 until its next move would end closer than
    D_min: that move is refused (it stays, ``info["separation_held"]``), no collision is flagged or penalised,
    and its slot energy is eq. 15 at zero speed (hover power, the kinetic energy it loses, no climb)."""
    env = star_ris_uvaa.parallel_env(
        fast_path=fast_path,
        n_uavs=3,
        ris_rows=2,
        ris_cols=3,
        horizon=30,
        separation_constraint="hold",
        horizontal_action="polar",  # _move_towards gives eq. 19's (speed, heading)
    )
    config = env.config
    _, infos = env.reset(seed=8)
    positions = infos["uav_0"]["uav_positions"]
    hover = np.array([1.0, 0.0, 0.0, 0.0])
    held, speed = [], 0.0
    for offset in [None] * 12 + [np.array([0.6, 0.0, 0.0])] * 2 + [np.array([0.4, 0.0, 0.0])] * 6:
        target = positions[0] + (np.zeros(3) if offset is None else offset)
        actions = {"uav_0": hover, "uav_1": _move_towards(positions[1], target, config), "uav_2": hover}
        infos = env.step(actions)[4]
        info = infos["uav_0"]
        previous, positions = positions, info["uav_positions"]
        assert not info["collisions"].any() and info["constraints"]["separation_17f"]
        assert np.all(info["reward_terms"]["collision_penalty"] == 0.0)
        assert not info["separation_held"][[0, 2]].any()  # hovering UAVs are never held
        held.append(bool(info["separation_held"][1]))
        if held[-1]:
            np.testing.assert_array_equal(positions[1], previous[1])
            expected = propulsion_power(0.0, config) * config.slot_s - 0.5 * config.uav_mass_kg * speed**2
            assert info["energy_j"][1] == pytest.approx(expected, rel=1e-9)
        speed = float(np.linalg.norm(positions[1] - previous[1]) / config.slot_s)
    # straight at UAV 0 it was held short of it; 0.6 m off was allowed, every move to 0.4 m refused
    assert held[11] and held[12:14] == [False, False] and all(held[14:])
    assert np.linalg.norm(positions[1] - positions[0]) == pytest.approx(0.6, abs=1e-9)


def _twin_envs(fast_path: bool, parallel: bool) -> tuple[Any, Any]:
    build = star_ris_uvaa.parallel_env if parallel else star_ris_uvaa.StarRisUvaaEnv
    envs = [build(fast_path=fast_path, n_uavs=3, ris_rows=2, ris_cols=3, horizon=20) for _ in range(2)]
    for env in envs:
        env.reset(seed=21)
    return envs[0], envs[1]


@PATHS
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_action_raises_and_leaves_the_state_unchanged(fast_path: bool, bad: float) -> None:
    env, twin = _twin_envs(fast_path, parallel=False)
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 12))
    for action in actions[:2]:
        assert data_equivalence(env.step(action), twin.step(action))
    poisoned = actions[2].copy()
    poisoned[5] = bad  # UAV 1
    with pytest.raises(ValueError, match=r"UAV\(s\) \[1\] are NaN or infinite"):
        env.step(poisoned)
    # The next valid steps equal what they would have been without the bad call.
    for action in actions[2:]:
        assert data_equivalence(env.step(action), twin.step(action))
    penv, ptwin = _twin_envs(fast_path, parallel=True)
    good = {a: np.array([0.5, 4.0, 0.3, 1.0]) for a in penv.agents}
    with pytest.raises(ValueError, match=r"actions of UAV\(s\) \[2\] contain NaN or infinite values"):
        penv.step({**good, "uav_2": np.array([0.5, bad, 0.3, 1.0])})
    assert data_equivalence(penv.step(good), ptwin.step(good))


@PATHS
def test_finite_out_of_range_actions_are_clipped(fast_path: bool) -> None:
    env, twin = _twin_envs(fast_path, parallel=False)
    rng = np.random.default_rng(4)
    for _ in range(5):
        action = rng.uniform(-5, 5, 12)
        assert data_equivalence(env.step(action), twin.step(np.clip(action, -1, 1)))
    penv, ptwin = _twin_envs(fast_path, parallel=True)
    low, high = penv.action_space("uav_0").low.astype(float), penv.action_space("uav_0").high.astype(float)
    wild = np.array([3.0, 250.0, -9.0, -40.0])
    assert data_equivalence(
        penv.step({a: wild for a in penv.agents}), ptwin.step({a: np.clip(wild, low, high) for a in ptwin.agents})
    )


@PATHS
def test_hover_and_max_endurance_flight_energy(fast_path: bool) -> None:
    """Hovering from rest costs P(0) dt = 168.48 J; level flight at v_me costs P(v_me) dt = 126.0 J a slot."""
    # This file's physical_to_normalised is eq. 19's polar map.
    env = star_ris_uvaa.StarRisUvaaEnv(fast_path=fast_path, n_uavs=2, ris_rows=2, ris_cols=3, horizontal_action="polar")
    config = env.config
    _, info = env.reset(seed=1)
    hover = physical_to_normalised(env, np.tile([1.0, 0.0, 0.0, 0.0], (2, 1)))
    _, _, _, _, info = env.step(hover)
    np.testing.assert_allclose(info["energy_j"], propulsion_power(0.0, config) * config.slot_s, rtol=1e-9)
    np.testing.assert_allclose(info["energy_j"], 168.48, atol=5e-3)
    # The default energy scale (energy_scale_j = 0) is the hover energy of a slot: hovering scores -1.
    np.testing.assert_allclose(info["reward_terms"]["energy"], -1.0, rtol=1e-9)
    v_me = env.velocity_guidance["v_me"]
    low, high = area(config)
    corners = np.array([[x, y] for x in (low[0], high[0]) for y in (low[1], high[1])])
    far = corners[np.argmax(np.linalg.norm(corners[None] - info["uav_positions"][:, None, :2], axis=-1), axis=1)]
    heading = np.arctan2(far[:, 1] - info["uav_positions"][:, 1], far[:, 0] - info["uav_positions"][:, 0])
    fly = physical_to_normalised(env, np.column_stack([np.ones(2), np.full(2, v_me), heading, np.zeros(2)]))
    _, _, _, _, info = env.step(fly)  # accelerating from hover adds m v^2 / 2
    np.testing.assert_allclose(
        info["energy_j"], propulsion_power(v_me, config) + 0.5 * config.uav_mass_kg * v_me**2, rtol=1e-6
    )
    _, _, _, _, info = env.step(fly)
    np.testing.assert_allclose(info["energy_j"], propulsion_power(v_me, config) * config.slot_s, rtol=1e-6)
    np.testing.assert_allclose(info["energy_j"], 126.0, atol=0.05)


@PATHS
def test_zero_excitation_radiates_nothing(fast_path: bool) -> None:
    env = star_ris_uvaa.parallel_env(fast_path=fast_path, n_uavs=3, ris_rows=2, ris_cols=3)
    env.reset(seed=0)
    _, rewards, _, _, infos = env.step({a: np.array([0.0, 2.0, 0.0, 0.0]) for a in env.agents})
    info = infos["uav_0"]
    assert info["rate_bps"] == 0.0 and info["rate_k_bps"] == 0.0 and not info["qos_met"]
    assert np.all(info["reward_terms"]["rate"] == 0.0) and all(np.isfinite(list(rewards.values())))


def _packed_swarm_env(n_uavs: int, side_m: float) -> star_ris_uvaa.StarRisUvaaEnv:
    """``n_uavs`` UAVs in a cube of ``side_m`` metres, a 2 x 3 STAR-RIS."""
    return star_ris_uvaa.StarRisUvaaEnv(
        n_uavs=n_uavs,
        uav_area_x_m=(1450.0, 1450.0 + side_m),
        uav_area_y_m=(1440.0, 1440.0 + side_m),
        uav_altitude_m=(60.0, 60.0 + side_m),
        ris_rows=2,
        ris_cols=3,
    )


def test_initial_state_respects_the_area_and_the_separation() -> None:
    for seed in range(5):
        env = _packed_swarm_env(40, 2.0)
        _, info = env.reset(seed=seed)
        positions = info["uav_positions"]
        low, high = area(env.config)
        assert np.all((positions >= low) & (positions <= high))
        distances = np.linalg.norm(positions[:, None] - positions[None], axis=-1) + np.eye(40)
        assert distances.min() >= env.config.min_separation_m
        users = info["user_positions"]
        assert env.config.user_k_area_x_m[0] <= users[0, 0] <= env.config.user_k_area_x_m[1]
        assert env.config.user_j_area_y_m[0] <= users[1, 1] <= env.config.user_j_area_y_m[1]
    crowded = _packed_swarm_env(50, 0.5)
    with pytest.raises(ValueError, match="could not place the UAVs with min_separation_m"):
        crowded.reset(seed=0)
