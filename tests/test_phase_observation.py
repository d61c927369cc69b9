"""``observe_phases``: each UAV's phase toward the users relative to the array's, in its observation block."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.physics.array import phase_offsets
from star_ris_uvaa.scenario import Scenario
from star_ris_uvaa.scripted_family import BestScriptedPolicy

SMALL = {"n_uavs": 4, "ris_rows": 2, "ris_cols": 3, "horizon": 12}


def test_phase_offsets_of_known_terms() -> None:
    # two unit terms at 0 and pi/2: the resultant is at pi/4, so the offsets are -pi/4 and +pi/4
    terms = np.exp(1j * np.array([[0.0, np.pi / 2], [1.0, 1.0]]))
    np.testing.assert_allclose(phase_offsets(terms), [[-np.pi / 4, np.pi / 4], [0.0, 0.0]], atol=1e-12)
    # a vanishing resultant gives 0 for every element, not NaN
    np.testing.assert_array_equal(phase_offsets(np.array([[1.0, -1.0]])), [[0.0, 0.0]])


def _geometric_offsets(scenario: Scenario, positions: np.ndarray, users: np.ndarray) -> np.ndarray:
    """Eq. 3 with eq. 3's steering to the STAR-RIS written out: ``k (u_user - u_S) . (p_m - c)`` per UAV."""
    centre = positions.mean(axis=0)

    def unit(v: np.ndarray) -> np.ndarray:
        return v / np.linalg.norm(v)

    rows = []
    for user in users:
        towards = unit(np.append(user, 0.0) - centre) - unit(scenario.ris_center - centre)
        phases = scenario.wavenumber * (positions - centre) @ towards
        resultant = np.exp(1j * phases).sum()
        rows.append(np.angle(np.exp(1j * phases) * np.conj(resultant)))
    return np.array(rows)


def test_far_field_offsets_match_the_geometry_written_out() -> None:
    scenario = Scenario(ScenarioConfig())
    rng = np.random.default_rng(4)
    positions = np.array([1500.0, 1420.0, 70.0]) + rng.uniform(-30.0, 30.0, (8, 3))
    users = np.array([[1490.0, 1530.0], [1510.0, 1560.0]])
    np.testing.assert_allclose(
        scenario.user_phase_offsets(positions, users), _geometric_offsets(scenario, positions, users), atol=1e-9
    )


def test_a_line_perpendicular_to_both_phase_gradients_is_in_phase_toward_both_users() -> None:
    """The ``coherent`` line of ``best_scripted``: every UAV's offset is 0 toward K and toward J."""
    scenario = Scenario(ScenarioConfig())
    centre = np.array([1500.0, 1440.0, 65.0])
    users = np.array([[1480.0, 1530.0], [1520.0, 1580.0]])
    ground = np.column_stack([users, np.zeros(2)])
    to_ris = (scenario.ris_center - centre) / np.linalg.norm(scenario.ris_center - centre)
    gradients = (ground - centre) / np.linalg.norm(ground - centre, axis=1)[:, None] - to_ris
    axis = np.cross(gradients[0], gradients[1])
    positions = centre + np.outer(np.arange(8) - 3.5, 0.6 * axis / np.linalg.norm(axis))
    assert np.abs(scenario.user_phase_offsets(positions, users)).max() < 1e-6
    # moved by a quarter wavelength along K's gradient, one UAV leads K's resultant by about pi/2 (less its pull
    # on the resultant), and J's by the projection of that move on J's gradient
    shifted = positions.copy()
    shifted[0] += 0.25 * scenario.config.wavelength_m * gradients[0] / np.linalg.norm(gradients[0]) ** 2
    offsets = scenario.user_phase_offsets(shifted, users)
    np.testing.assert_allclose(offsets, _geometric_offsets(scenario, shifted, users), atol=1e-9)
    assert 0.3 * np.pi < offsets[0, 0] < 0.5 * np.pi


def test_exact_and_far_field_offsets_agree_for_a_compact_swarm() -> None:
    """A 30 cm swarm 60-90 m from the users is in their far field (2 D^2 / lambda is about 1.4 m at 2.4 GHz)."""
    far, exact = (Scenario(ScenarioConfig(array_model=model)) for model in ("far_field", "exact"))
    rng = np.random.default_rng(1)
    positions = np.array([1500.0, 1420.0, 70.0]) + rng.uniform(-0.15, 0.15, (8, 3))
    users = np.array([[1490.0, 1530.0], [1510.0, 1560.0]])
    np.testing.assert_allclose(
        exact.user_phase_offsets(positions, users), far.user_phase_offsets(positions, users), atol=0.02
    )


@pytest.mark.parametrize("fast_path", [True, False], ids=["fast", "reference"])
def test_the_observation_holds_the_state_of_eq_18_and_the_offsets(fast_path: bool) -> None:
    envs = [
        gymnasium.make(star_ris_uvaa.ENV_ID, fast_path=fast_path, observe_phases=phases, **SMALL)
        for phases in (False, True)
    ]
    plain, with_phases = (env.reset(seed=7)[0] for env in envs)
    n = SMALL["n_uavs"]
    assert with_phases.shape == envs[1].observation_space.shape == (7 * n + 4,)
    assert envs[1].unwrapped.observation_layout == {"per_agent": 7, "shared": 4}
    rng = np.random.default_rng(0)
    for _ in range(5):
        action = rng.uniform(-1.0, 1.0, envs[0].action_space.shape).astype(np.float32)
        (plain, *_), (with_phases, *_, info) = (env.step(action) for env in envs)
        blocks = with_phases[: 7 * n].reshape(n, 7)
        np.testing.assert_array_equal(blocks[:, :3].reshape(-1), plain[: 3 * n])
        np.testing.assert_array_equal(with_phases[7 * n :], plain[3 * n :])
        offsets = envs[1].unwrapped._simulator.scenario.user_phase_offsets(
            info["uav_positions"], info["user_positions"]
        )
        np.testing.assert_allclose(blocks[:, 3::2], np.cos(offsets).T, atol=1e-6)
        np.testing.assert_allclose(blocks[:, 4::2], np.sin(offsets).T, atol=1e-6)
        assert envs[1].observation_space.contains(with_phases)


def test_the_fast_path_and_the_reference_observe_the_same_offsets() -> None:
    envs = [
        gymnasium.make(star_ris_uvaa.ENV_ID, fast_path=fast_path, observe_phases=True, **SMALL)
        for fast_path in (True, False)
    ]
    observations = [env.reset(seed=3)[0] for env in envs]
    rng = np.random.default_rng(2)
    for _ in range(4):
        action = rng.uniform(-1.0, 1.0, envs[0].action_space.shape).astype(np.float32)
        observations = [env.step(action)[0] for env in envs]
    np.testing.assert_allclose(observations[0], observations[1], atol=1e-5)


def test_scripted_policies_read_positions_through_the_phase_features() -> None:
    """``best_scripted`` flies the same actions from either observation of the same state."""
    envs = [gymnasium.make(star_ris_uvaa.ENV_ID, observe_phases=phases, horizon=12) for phases in (False, True)]
    policies = [BestScriptedPolicy(env.unwrapped.config) for env in envs]
    observations = [env.reset(seed=11)[0] for env in envs]
    for _ in range(6):
        actions = [policy.predict(obs, deterministic=True)[0] for policy, obs in zip(policies, observations)]
        np.testing.assert_allclose(actions[0], actions[1], atol=1e-5)
        observations = [env.step(actions[0])[0] for env in envs]
