"""Every ScenarioConfig field is honoured by every view: the PettingZoo parallel view (physical and normalised
actions), its AEC view and the centralised ``StarRisUvaa-v0``; and SuperSuit trains in the default frame.

A field either reaches the shared simulator's config (its physics is the simulator's, so every view honours it
by construction) or, for the fields that the views read themselves (agents, spaces, the action frame and its
bounds), changes what the view offers or flies. A new field fails :func:`test_the_table_lists_every_field`
until it is listed here with a value to try.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig

SMALL: dict[str, Any] = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 20}

#: A valid value other than the one of SMALL's config for every field.
OTHER_VALUES: dict[str, Any] = {
    "n_uavs": 2,
    "uav_area_x_m": (1440.0, 1560.0),
    "uav_area_y_m": (1340.0, 1450.0),
    "uav_altitude_m": (50.0, 90.0),
    "min_separation_m": 1.0,
    "max_horizontal_speed_mps": 15.0,
    "min_horizontal_speed_mps": 1.0,
    "max_vertical_speed_mps": 3.0,
    "horizontal_action": "polar",
    "velocity_exponent": 3.0,
    "area_constraint": "penalty",
    "separation_constraint": "penalty",
    "steering": "none",
    "array_model": "exact",
    "observe_phases": True,
    "residual_base": "hover",
    "residual_offset_m": 0.05,
    "residual_excitation": 0.5,
    "ris_rows": 3,
    "ris_cols": 4,
    "ris_center_m": (1500.0, 1500.0, 25.0),
    "ris_spacing_wavelengths": 0.25,
    "ris_controller": "cophase",
    "user_k_area_x_m": (1470.0, 1530.0),
    "user_k_area_y_m": (1400.0, 1480.0),
    "user_j_area_x_m": (1470.0, 1530.0),
    "user_j_area_y_m": (1520.0, 1600.0),
    "user_memory": 0.5,
    "user_mean_speed_mps": 2.0,
    "user_speed_std_mps": 0.3,
    "user_direction_std_rad": 0.5,
    "carrier_hz": 5e9,
    "transmit_power_w": 0.2,
    "bandwidth_hz": 1e6,
    "noise_psd_dbm_per_hz": -150.0,
    "path_loss_exponent_uav_ris": 2.2,
    "path_loss_exponent_ris_user": 2.5,
    "path_loss_exponent_direct": 3.0,
    "rician_factor": 5.0,
    "direct_blockage_db": 10.0,
    "array_efficiency": 0.9,
    "qos_min_rate_k_bps": 2e5,
    "qos_min_rate_j_bps": 2e5,
    "uav_mass_kg": 3.0,
    "aircraft_weight_n": 25.0,
    "rotor_tip_speed_mps": 110.0,
    "rotor_induced_velocity_mps": 4.5,
    "air_density_kg_m3": 1.1,
    "rotor_disc_area_m2": 0.6,
    "fuselage_drag_ratio": 0.5,
    "rotor_solidity": 0.06,
    "profile_drag_coefficient": 0.01,
    "blade_angular_velocity_rad_s": 280.0,
    "rotor_radius_m": 0.45,
    "induced_power_correction": 0.12,
    "slot_s": 0.5,
    "horizon": 10,
    "atso_t_init": 2.0,
    "atso_cooling": 0.9,
    "atso_t_min": 0.2,
    "atso_amplitude_candidates": 5,
    "atso_phase_candidates": 3,
    "atso_amplitude_spread": 0.4,
    "atso_phase_spread_rad": 2.0,
    "atso_selection_scale": 0.1,
    "atso_objective": "paper_power",
    "rate_weight": 2.0,
    "energy_weight": 0.5,
    "rate_scale_bps": 2e6,
    "energy_scale_j": 100.0,
    "proximity_weight": 0.3,
    "boundary_weight": 0.1,
    "reference_point_m": (1500.0, 1400.0, 75.0),
    "penalty_epsilon": 0.3,
    "penalty_ramp_slots": 10,
    "infeasible_reward": "add",
    "difference_rewards": True,
    "guidance_speed_std_mps": 2.0,
    "fast_path": False,
}

#: The fields that the views read themselves, besides handing them to the simulator.
VIEW_FIELDS = (
    "n_uavs",
    "horizontal_action",
    "min_horizontal_speed_mps",
    "max_horizontal_speed_mps",
    "max_vertical_speed_mps",
    "observe_phases",
)
#: The fields that only the views with normalised actions read (the map from [-1, 1] to a velocity).
NORMALISED_VIEW_FIELDS = ("velocity_exponent",)

#: Two actions of every UAV as fractions of its action box (one with a zero Cartesian velocity).
RELATIVE_ACTIONS = np.array([[0.9, 0.5, 0.5, 0.7], [0.9, 0.8, 0.3, 0.7]])


def _parallel(**kwargs: Any) -> Any:
    return star_ris_uvaa.parallel_env(**kwargs)


def _parallel_normalised(**kwargs: Any) -> Any:
    return star_ris_uvaa.parallel_env(normalised_actions=True, **kwargs)


def _aec(**kwargs: Any) -> Any:
    return star_ris_uvaa.env(**kwargs)


def _centralised(**kwargs: Any) -> Any:
    return gymnasium.make(star_ris_uvaa.ENV_ID, **kwargs)


VIEWS: dict[str, Callable[..., Any]] = {
    "parallel": _parallel,
    "parallel_normalised": _parallel_normalised,
    "aec": _aec,
    "centralised": _centralised,
}


def _simulator_config(view: Any) -> ScenarioConfig:
    unwrapped = view.unwrapped  # the AEC wrappers' and gymnasium.make's unwrapped: the view itself
    simulator = unwrapped.simulator if hasattr(unwrapped, "simulator") else unwrapped._simulator
    return simulator.config


def _what_the_view_offers_and_flies(view: Any) -> tuple[Any, ...]:
    """Agents, spaces, and the physical actions ``(I, v, phi, omega)`` flown for :data:`RELATIVE_ACTIONS`."""
    unwrapped = view.unwrapped
    if isinstance(unwrapped, star_ris_uvaa.StarRisUvaaEnv):
        space, observation_space, agents = view.action_space, view.observation_space, unwrapped.n_agents
        low, high = space.low.reshape(-1, 4), space.high.reshape(-1, 4)
        flown = [unwrapped.to_physical((low + r * (high - low)).reshape(-1)) for r in RELATIVE_ACTIONS]
    else:
        agents = tuple(view.possible_agents)
        space, observation_space = view.action_space(agents[0]), view.observation_space(agents[0])
        low, high = space.low, space.high
        flown = [unwrapped.to_physical(np.tile(low + r * (high - low), (len(agents), 1))) for r in RELATIVE_ACTIONS]
    return agents, space, observation_space, np.round(np.stack(flown), 9).tolist()


def test_the_table_lists_every_field() -> None:
    fields = [spec.name for spec in dataclasses.fields(ScenarioConfig)]
    assert sorted(OTHER_VALUES) == sorted(fields)
    base = ScenarioConfig(**SMALL)
    for name, value in OTHER_VALUES.items():
        assert getattr(base.replace(**{name: value}), name) != getattr(base, name), name


@pytest.mark.parametrize("view", list(VIEWS))
@pytest.mark.parametrize("field", list(OTHER_VALUES))
def test_every_field_reaches_the_simulator_of_every_view(field: str, view: str) -> None:
    """The view's simulator runs the config with the field changed and nothing else dropped or changed."""
    built = VIEWS[view](**{**SMALL, field: OTHER_VALUES[field]})
    assert _simulator_config(built) == ScenarioConfig(**SMALL).replace(**{field: OTHER_VALUES[field]})


@pytest.mark.parametrize("view", list(VIEWS))
@pytest.mark.parametrize("field", VIEW_FIELDS)
def test_the_fields_a_view_reads_change_what_it_offers_or_flies(field: str, view: str) -> None:
    default = _what_the_view_offers_and_flies(VIEWS[view](**SMALL))
    changed = _what_the_view_offers_and_flies(VIEWS[view](**{**SMALL, field: OTHER_VALUES[field]}))
    assert changed != default


@pytest.mark.parametrize("view", list(VIEWS))
@pytest.mark.parametrize("field", NORMALISED_VIEW_FIELDS)
def test_the_normalised_action_fields_change_what_only_normalised_views_fly(field: str, view: str) -> None:
    default = _what_the_view_offers_and_flies(VIEWS[view](**SMALL))
    changed = _what_the_view_offers_and_flies(VIEWS[view](**{**SMALL, field: OTHER_VALUES[field]}))
    assert (changed != default) == (view in ("parallel_normalised", "centralised"))


@pytest.mark.parametrize("normalised", [False, True], ids=["physical", "normalised"])
def test_the_frame_of_horizontal_action_is_flown_by_the_parallel_view(normalised: bool) -> None:
    """The same velocity (3, -4) m/s, as each frame writes it, moves a UAV by (3, -4) m in one 1 s slot."""
    v_max = 20.0
    actions = {
        ("cartesian", False): [1.0, 3.0, -4.0, 0.0],
        ("polar", False): [1.0, 5.0, math.atan2(-4.0, 3.0), 0.0],
        ("cartesian", True): [1.0, 3.0 / v_max, -4.0 / v_max, 0.0],
        ("polar", True): [1.0, 5.0 / v_max * 2 - 1, math.atan2(-4.0, 3.0) / math.pi, 0.0],
    }
    for frame in ("cartesian", "polar"):
        env = star_ris_uvaa.parallel_env(
            horizontal_action=frame,
            normalised_actions=normalised,
            separation_constraint="penalty",
            area_constraint="penalty",
            uav_area_x_m=(1400.0, 1600.0),
            uav_area_y_m=(1250.0, 1450.0),
            **SMALL,
        )
        _, infos = env.reset(seed=1)
        before = infos["uav_0"]["uav_positions"]
        action = np.array(actions[frame, normalised])
        _, _, _, _, infos = env.step(dict.fromkeys(env.agents, action))
        moved = infos["uav_0"]["uav_positions"] - before
        inside = ~infos["uav_0"]["out_of_bounds"]
        assert inside.any()
        np.testing.assert_allclose(moved[inside], np.tile([3.0, -4.0, 0.0], (int(inside.sum()), 1)), atol=1e-9)


def test_normalised_actions_is_a_bool_of_the_pettingzoo_views_only() -> None:
    with pytest.raises(TypeError, match="normalised_actions must be True or False"):
        star_ris_uvaa.parallel_env(normalised_actions="yes", **SMALL)
    with pytest.raises(ValueError, match="normalised_actions"):
        star_ris_uvaa.StarRisUvaaEnv(normalised_actions=True, **SMALL)
    with pytest.raises(ValueError, match="normalised_actions"):
        gymnasium.make(star_ris_uvaa.ENV_ID, normalised_actions=False, **SMALL)
    aec = star_ris_uvaa.env(normalised_actions=True, **SMALL)
    assert aec.action_space("uav_1") == gymnasium.spaces.Box(-1.0, 1.0, (4,), np.float32)


def _supersuit_vec(parallel: Any) -> Any:
    import supersuit

    markov = supersuit.pettingzoo_env_to_vec_env_v1(parallel)
    return supersuit.concat_vec_envs_v1(markov, 1, num_cpus=0, base_class="stable_baselines3")


def test_supersuit_vector_env_flies_the_default_cartesian_frame() -> None:
    """Through SuperSuit each UAV entry's action is the default frame's (I, v_x, v_y, omega) in m/s."""
    parallel = star_ris_uvaa.parallel_env(separation_constraint="penalty", **SMALL)
    v_max, w_max = parallel.config.max_horizontal_speed_mps, parallel.config.max_vertical_speed_mps
    assert _supersuit_vec(parallel).action_space == gymnasium.spaces.Box(
        np.array([0.0, -v_max, -v_max, -w_max], np.float32), np.array([1.0, v_max, v_max, w_max], np.float32)
    )
    parallel.reset(seed=0)  # seeds the generator SuperSuit copies; its vector env has no seed() for SB3 to call
    vec = _supersuit_vec(parallel)
    vec.reset()
    hover = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1)).astype(np.float32)
    before = vec.step(hover)[3][0]["uav_positions"]
    velocities = np.array([[3.0, -4.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 2.0, -0.5]])
    after = vec.step(np.column_stack([np.ones(3), velocities]).astype(np.float32))[3][0]["uav_positions"]
    scenario = parallel.simulator.scenario
    inside = np.all((before + velocities > scenario.area_low) & (before + velocities < scenario.area_high), axis=1)
    assert inside.any()
    np.testing.assert_allclose((after - before)[inside], velocities[inside], atol=1e-6)


@pytest.mark.slow
def test_sac_through_supersuit_learns_in_the_default_frame() -> None:
    """SB3's SAC, one policy shared by the UAVs through SuperSuit, in the default (Cartesian) frame: after 1,000
    slots its deterministic policy earns more team reward than hovering and than random actions."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.utils import set_random_seed

    tiny = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
    parallel = star_ris_uvaa.parallel_env(**tiny)
    assert parallel.config.horizontal_action == "cartesian" and not parallel.normalised_actions
    parallel.reset(seed=0)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        set_random_seed(0)
        model = SAC("MlpPolicy", _supersuit_vec(parallel), learning_starts=100, batch_size=64, verbose=0)
        model.action_space.seed(0)
        model.learn(1000)
    finally:
        torch.set_num_threads(threads)

    def team_return(policy: Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]) -> float:
        env = star_ris_uvaa.parallel_env(**tiny)
        returns = []
        for seed in range(100, 105):
            observations, _ = env.reset(seed=seed)
            total = 0.0
            while env.agents:
                observations, rewards, _, _, _ = env.step(policy(observations))
                total += float(np.mean(list(rewards.values())))
            returns.append(total)
        return float(np.mean(returns))

    space = parallel.action_space("uav_0")
    space.seed(1)
    trained = team_return(lambda obs: {a: model.predict(o, deterministic=True)[0] for a, o in obs.items()})
    hover = team_return(lambda obs: dict.fromkeys(obs, np.array([1.0, 0.0, 0.0, 0.0])))
    random = team_return(lambda obs: {a: space.sample() for a in obs})
    assert trained > hover + 10.0 and trained > random + 10.0, (trained, hover, random)
