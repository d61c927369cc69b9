"""The exact (spherical-wave) UVAA model, ``array_model="exact"``, against eq. 3's far field and analytic cases.

Where the two models must agree: one UAV (exactly), and a compact swarm seen from thousands of apertures
(the far field's error falls as 1 / distance). Where they must differ: the default geometry, whose 100 m
flight box puts the STAR-RIS deep in the swarm's near field. Analytic: two UAVs on a line, receivers on
its endfire and broadside axes and off them, the steered sum at the focal point. Both paths (compiled and
numpy reference) must agree under the exact model as they do under the far field.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from benchmarks.array_models import gain_statistics, markdown
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.physics import array, nearfield
from star_ris_uvaa.physics.geometry import displacement

WAVELENGTH = 299_792_458.0 / 2.4e9
K = 2.0 * np.pi / WAVELENGTH
COMPACT_DISTANT_BOX = {
    "uav_area_x_m": (1499.8, 1500.2),
    "uav_area_y_m": (1099.8, 1100.2),
    "uav_altitude_m": (400.0, 400.4),
}
"""A flight box 0.4 m (3 wavelengths) wide, about 560 m from the STAR-RIS and the users."""


@pytest.mark.parametrize("distance", [0.7, 3.0, 40.0, 5000.0])
@pytest.mark.parametrize("exponent", [2.0, 3.6])
def test_two_uavs_on_a_line_phase_difference_is_k_times_path_difference(distance: float, exponent: float) -> None:
    spacing = 3.3 * WAVELENGTH
    centre = np.array([12.0, -4.0, 70.0])
    axis = np.array([0.6, 0.8, 0.0])
    broadside = np.array([-0.8, 0.6, 0.0])
    positions = centre + np.outer([-0.5, 0.5], axis) * spacing
    off_axis = (axis + broadside) / np.sqrt(2.0)
    receivers = centre + distance * np.vstack([axis, -axis, broadside, off_axis])
    terms = nearfield.path_terms(positions, receivers, centre, K, exponent)  # (R, 2)
    lengths = np.linalg.norm(positions[None, :, :] - receivers[:, None, :], axis=-1)
    path_difference = lengths[:, 1] - lengths[:, 0]
    ratio = terms[:, 1] / terms[:, 0]
    np.testing.assert_allclose(ratio / np.abs(ratio), np.exp(-1j * K * path_difference), rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.abs(ratio),
        (np.maximum(lengths[:, 0], 1.0) / np.maximum(lengths[:, 1], 1.0)) ** (exponent / 2),  # 1 m floor
        rtol=1e-12,
    )
    # On the endfire axis the path difference is the spacing at any distance (the far field's k s cos 0),
    # on the broadside axis it is zero; off the axes the exact difference departs from the far field's s cos 45
    # by O(s^3 / R^2) (the symmetric pair cancels the even orders).
    assert path_difference[0] == pytest.approx(-spacing, rel=1e-9)  # UAV 1 is nearer the receiver on +axis
    assert path_difference[1] == pytest.approx(spacing, rel=1e-9)
    assert path_difference[2] == pytest.approx(0.0, abs=1e-9)
    far_field_difference = -spacing / np.sqrt(2.0)
    curvature = abs(path_difference[3] - far_field_difference)
    if distance < spacing * 2:
        assert curvature > 0.01 * WAVELENGTH
    elif distance > spacing * 50:
        assert curvature < 1e-3 * WAVELENGTH


def test_one_uav_is_the_same_in_both_models(rng: np.random.Generator) -> None:
    position = rng.uniform(-50.0, 50.0, (1, 3))
    receivers = rng.uniform(-200.0, 200.0, (5, 3))
    terms = nearfield.path_terms(position, receivers, position[0], K, 3.6)
    np.testing.assert_allclose(terms, np.ones((5, 1)), rtol=0, atol=1e-12)
    assert nearfield.exact_steering_phases(position, receivers[0], position[0], K) == pytest.approx([0.0], abs=1e-12)


def test_exact_steering_co_phases_every_path_at_the_focal_point(rng: np.random.Generator) -> None:
    for _ in range(10):
        positions = rng.uniform(-50.0, 50.0, (7, 3)) + np.array([0.0, 0.0, 80.0])
        centre = positions.mean(axis=0)
        focus = rng.uniform(-60.0, 60.0, 3)
        currents = rng.uniform(0.0, 1.0, 7)
        excitations = array.element_excitations(currents, nearfield.exact_steering_phases(positions, focus, centre, K))
        af = nearfield.exact_array_factor(excitations, positions, focus[None], centre, K, 2.0)
        _, reference = displacement(centre, focus[None])
        _, lengths = displacement(focus, positions)
        expected = np.sum(currents * reference[0] / lengths)  # co-phased: the amplitudes add
        assert af[0].real == pytest.approx(expected, rel=1e-9)
        assert abs(af[0].imag) < 1e-9 * expected


def _gains(positions: np.ndarray, receivers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``4 pi |AF|^2 / int |AF|^2`` toward each receiver under both models, each steered to ``receivers[0]``."""
    centre = positions.mean(axis=0)
    relative = positions - centre
    directions, _ = displacement(centre, receivers)
    far = array.element_excitations(np.ones(len(positions)), array.steering_phases(relative, directions[0], K))
    exact_phases = nearfield.exact_steering_phases(positions, receivers[0], centre, K)
    exact = array.element_excitations(np.ones(len(positions)), exact_phases)
    far_gain = np.abs(array.array_factor(far, relative, directions, K)) ** 2
    far_gain *= 4 * np.pi / array.normalising_integral_closed_form(far, relative, K)
    exact_gain = np.abs(nearfield.exact_array_factor(exact, positions, receivers, centre, K, 2.0)) ** 2
    exact_gain *= 4 * np.pi / array.normalising_integral_closed_form(exact, relative, K)
    return far_gain, exact_gain


def test_a_compact_swarm_far_away_has_the_far_field_gains(rng: np.random.Generator) -> None:
    """Six UAVs within 3 wavelengths: at 1000 apertures every gain is the far field's to 0.2% of the peak,
    and the difference falls as 1 / distance (phase curvature and amplitude taper are both O(D / R))."""
    errors: dict[int, list[float]] = {100: [], 1000: []}
    for _ in range(20):
        positions = rng.uniform(-1.5, 1.5, (6, 3)) * WAVELENGTH + np.array([10.0, -20.0, 60.0])
        centre = positions.mean(axis=0)
        aperture = float(np.max(np.linalg.norm(positions[:, None] - positions[None], axis=-1)))
        directions = rng.normal(size=(5, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        for apertures, found in errors.items():
            far, exact = _gains(positions, centre + apertures * aperture * directions)
            found.append(float(np.max(np.abs(exact - far)) / far.max()))
    assert max(errors[1000]) < 2e-3
    ratios = np.array(errors[1000]) / np.array(errors[100])
    assert 0.05 < float(np.median(ratios)) < 0.2


def test_the_default_geometry_differs_most_on_the_star_ris() -> None:
    """A full-excitation swarm spread over the default flight box: the far field puts the steered gain N on every
    STAR-RIS element; the exact model focuses it on the STAR-RIS centre (gain about N there too) and leaves the
    rest of the surface a fraction of it. Toward user K (a sidelobe in both models) the gains stay of order 1."""
    n = ScenarioConfig().n_uavs
    gains = gain_statistics(draws=100, seed=3)
    far, exact = gains["far_field"], gains["exact"]
    assert far["ris_centre"]["mean"] == pytest.approx(n, rel=1e-3)  # steered: |AF|^2 = N^2, integral ~ 4 pi N
    assert far["ris_elements"]["mean"] == pytest.approx(
        far["ris_centre"]["mean"], rel=1e-12
    )  # one plane wave: every element alike
    assert exact["ris_centre"]["mean"] == pytest.approx(n, rel=0.1)
    assert exact["ris_elements"]["mean"] < n / 3
    assert 0.5 < exact["user_k"]["mean"] / far["user_k"]["mean"] < 2.0
    # ... but placement by placement the far field does not predict the exact sidelobe level toward K.
    assert abs(exact["user_k"]["correlation"]) < 0.5


def test_a_compact_distant_swarm_has_the_far_field_gains_placement_by_placement() -> None:
    gains = gain_statistics(draws=50, seed=4, n_uavs=3, min_separation_m=0.1, **COMPACT_DISTANT_BOX)
    far, exact = gains["far_field"], gains["exact"]
    assert exact["user_k"]["correlation"] > 0.99
    assert exact["ris_elements"]["mean"] == pytest.approx(far["ris_elements"]["mean"], rel=0.01)


def test_the_ris_channel_of_one_direction_is_eq_4(rng: np.random.Generator) -> None:
    weights = rng.normal(size=5) + 1j * rng.normal(size=5)
    response = np.exp(1j * rng.uniform(0.0, 2 * np.pi, 12))
    channel = nearfield.exact_uvaa_ris_channel(weights, 80.0, 1e-4, np.tile(response, (5, 1)), 2.0)
    np.testing.assert_allclose(channel, weights.sum() * np.sqrt(1e-4 / 80.0**2) * response, rtol=1e-12)


def _episode(overrides: dict[str, Any], seed: int = 5, steps: int = 12) -> tuple[np.ndarray, np.ndarray, Any]:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, horizon=steps, **overrides)
    actions = np.random.default_rng(seed + 1).uniform(-1.0, 1.0, (steps, *env.action_space.shape))
    env.reset(seed=seed)
    rates, rewards = [], []
    for action in actions:
        info = env.step(action)[-1]
        rates.append([info["rate_k_bps"], info["rate_j_bps"]])
        rewards.append(info["agent_rewards"])
    state = env.unwrapped._simulator.rng.bit_generator.state  # type: ignore[attr-defined]
    env.close()
    return np.array(rates), np.array(rewards), state


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"steering": "none"},
        {"ris_controller": "cophase"},
        {"ris_controller": "fixed", "n_uavs": 5, "ris_rows": 3, "ris_cols": 5, "direct_blockage_db": 10.0},
    ],
    ids=["defaults", "steering_none", "cophase", "fixed_blocked"],
)
def test_compiled_and_reference_paths_agree_under_the_exact_model(overrides: dict[str, Any]) -> None:
    fast = _episode({**overrides, "array_model": "exact"})
    reference = _episode({**overrides, "array_model": "exact", "fast_path": False})
    np.testing.assert_allclose(fast[0], reference[0], rtol=1e-9)
    np.testing.assert_allclose(fast[1], reference[1], rtol=1e-9, atol=1e-12)
    assert fast[2] == reference[2]  # the same draws in the same order


@pytest.mark.parametrize("fast_path", [True, False])
def test_one_uav_gives_the_same_episode_in_both_models(fast_path: bool) -> None:
    overrides = {"n_uavs": 1, "fast_path": fast_path}
    far = _episode({**overrides, "array_model": "far_field"})
    exact = _episode({**overrides, "array_model": "exact"})
    np.testing.assert_allclose(exact[0], far[0], rtol=1e-9)
    np.testing.assert_allclose(exact[1], far[1], rtol=1e-9, atol=1e-12)


def test_a_compact_distant_swarm_gives_the_far_field_rates() -> None:
    """Three UAVs in a 0.4 m cube (3 wavelengths) about 560 m from the STAR-RIS and the users: per slot the sum
    rate is the far field's to 3e-3 (co-phasing controller, the same draws)."""
    overrides = {"n_uavs": 3, "min_separation_m": 0.1, "ris_controller": "cophase", **COMPACT_DISTANT_BOX}
    far = _episode({**overrides, "array_model": "far_field"})[0].sum(axis=1)
    exact = _episode({**overrides, "array_model": "exact"})[0].sum(axis=1)
    np.testing.assert_allclose(exact, far, rtol=3e-3)
    assert not np.allclose(exact, far, rtol=1e-9)  # the models are not the same formula


def test_the_default_geometry_changes_the_rates() -> None:
    far = _episode({"ris_controller": "cophase", "array_model": "far_field"})[0]
    exact = _episode({"ris_controller": "cophase", "array_model": "exact"})[0]
    assert np.max(np.abs(exact - far) / far) > 0.05


def test_the_array_model_is_an_env_option_and_is_checked() -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, array_model="exact")
    assert env.unwrapped.config.array_model == "exact"  # type: ignore[attr-defined]
    env.close()
    assert ScenarioConfig().array_model == "far_field"
    with pytest.raises(ValueError, match="array_model must be one of"):
        ScenarioConfig(array_model="near")


def test_the_comparison_tables_name_both_models() -> None:
    text = markdown(gain_statistics(draws=3), None, draws=3, episodes=0)
    assert "| ris_elements |" in text and "`far_field`" in text and "`exact`" in text
    assert "Sum rate" not in text
