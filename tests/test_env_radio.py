"""One slot's radio physics (Scenario.radio_slot, eqs. 3-13) against an independent computation,
its fading statistics, and the scale of the rates against docs/modelling.md sec. 7."""

from __future__ import annotations

import cmath
import math
from typing import Any

import numpy as np
import pytest

from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.ris_control import CophaseController, RisConfiguration, RisProblem, objective_value
from star_ris_uvaa.scenario import Scenario

C = 299_792_458.0


class GivenController:
    """Returns a given configuration (drawing nothing from the env's generator)."""

    name = "given"

    def __init__(self, split: np.ndarray, phase_r: np.ndarray, phase_t: np.ndarray) -> None:
        self.split, self.phase_r, self.phase_t = split, phase_r, phase_t

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """Stateless."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        config = RisConfiguration(self.split, self.phase_r, self.phase_t, 0.0)
        return RisConfiguration(self.split, self.phase_r, self.phase_t, objective_value(problem, config.coefficients()))


class HalfSplitRandomPhases(GivenController):
    """Equal split, fresh uniform phases every slot (docs/modelling.md sec. 7's 'random RIS phases')."""

    def __init__(self) -> None:
        pass

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        phases = rng.uniform(0, 2 * np.pi, (2, problem.n_elements))
        self.split, self.phase_r, self.phase_t = np.full(problem.n_elements, 0.5), phases[0], phases[1]
        return super().configure(problem, rng)


def independent_slot(
    config: ScenarioConfig,
    uavs: np.ndarray,
    currents: np.ndarray,
    users: np.ndarray,
    split: np.ndarray,
    phase_r: np.ndarray,
    phase_t: np.ndarray,
    seed: int,
) -> dict[str, Any]:
    """Eqs. 3-13 for one slot written out element by element, from the paper and docs/modelling.md only.

    Conventions taken from the docs: the UVAA phase centre is the swarm's centroid; the STAR-RIS is a UPA
    in the x-z plane, rows along +z and columns along +x, element s = r * cols + q; its steering vector has
    phase -k (p_s - p_0) . u with u pointing from the RIS toward the far end; the slot's fading is
    ``2 + 2 N_S`` CN(0, 1) draws (direct K, direct J, NLoS K elements, NLoS J elements), each drawn as a
    (real, imaginary) pair of standard normals scaled by sqrt(1/2).
    """
    wavelength = C / config.carrier_hz
    k = 2 * math.pi / wavelength
    rho = (wavelength / (4 * math.pi)) ** 2
    noise = 10 ** ((config.noise_psd_dbm_per_hz + 10 * math.log10(config.bandwidth_hz) - 30) / 10)
    rows, cols = config.ris_rows, config.ris_cols
    n_s = rows * cols
    draws = np.random.default_rng(seed).standard_normal((2 + 2 * n_s, 2))
    fading = [complex(re, im) * math.sqrt(0.5) for re, im in draws]
    ris_c = np.array(config.ris_center_m)
    centre = uavs.mean(axis=0)
    rel = uavs - centre
    user_points = [np.array([x, y, 0.0]) for x, y in users]

    def angles(vector: np.ndarray) -> tuple[float, float]:
        unit = vector / np.linalg.norm(vector)
        return math.acos(unit[2]), math.atan2(unit[1], unit[0])

    def af(theta: float, phi: float, psi: list[float]) -> complex:
        return sum(
            currents[m]
            * cmath.exp(
                1j
                * (
                    psi[m]
                    + k
                    * (
                        rel[m, 0] * math.sin(theta) * math.cos(phi)
                        + rel[m, 1] * math.sin(theta) * math.sin(phi)
                        + rel[m, 2] * math.cos(theta)
                    )
                )
            )
            for m in range(len(uavs))
        )

    theta_s, phi_s = angles(ris_c - centre)
    if config.steering == "ris":
        psi = [
            -k
            * (
                x * math.sin(theta_s) * math.cos(phi_s)
                + y * math.sin(theta_s) * math.sin(phi_s)
                + z * math.cos(theta_s)
            )
            for x, y, z in rel
        ]
    else:
        psi = [0.0] * len(uavs)
    spacing = config.ris_spacing_wavelengths * wavelength
    elements = [
        ris_c + r * spacing * np.array([0.0, 0.0, 1.0]) + q * spacing * np.array([1.0, 0.0, 0.0])
        for r in range(rows)
        for q in range(cols)
    ]

    def steering(u: np.ndarray) -> list[complex]:
        return [cmath.exp(-1j * k * float((p - elements[0]) @ u)) for p in elements]

    to_uvaa = centre - ris_c
    a_ms = steering(to_uvaa / np.linalg.norm(to_uvaa))
    h_ms = [
        af(theta_s, phi_s, psi) * math.sqrt(rho * np.linalg.norm(to_uvaa) ** -config.path_loss_exponent_uav_ris) * a
        for a in a_ms
    ]
    beta = config.rician_factor
    integral = (
        4
        * math.pi
        * sum(
            (currents[m] * cmath.exp(1j * psi[m]) * (currents[n] * cmath.exp(1j * psi[n])).conjugate()).real
            * (1.0 if m == n else math.sin(k * np.linalg.norm(rel[m] - rel[n])) / (k * np.linalg.norm(rel[m] - rel[n])))
            for m in range(len(uavs))
            for n in range(len(uavs))
        )
    )
    out: dict[str, Any] = {"integral": integral, "cascade": [], "direct": [], "gains": [], "rates": []}
    for side, user in enumerate(user_points):
        d_user = np.linalg.norm(user - centre)
        direct = (
            af(*angles(user - centre), psi)
            * math.sqrt(rho * d_user**-config.path_loss_exponent_direct)
            * fading[side]
            * 10 ** (-config.direct_blockage_db / 20)
        )
        to_user = user - ris_c
        d_su = np.linalg.norm(to_user)
        a_su = steering(to_user / d_su)
        h_su = [
            math.sqrt(rho * d_su**-config.path_loss_exponent_ris_user)
            * (math.sqrt(beta / (1 + beta)) * a_su[s] + math.sqrt(1 / (1 + beta)) * fading[2 + side * n_s + s])
            for s in range(n_s)
        ]
        amplitude = np.sqrt(split) if side == 0 else np.sqrt(1 - split)
        phase = phase_r if side == 0 else phase_t
        y = sum(h_ms[s] * amplitude[s] * cmath.exp(1j * phase[s]) * h_su[s] for s in range(n_s)) + direct
        gain = 4 * math.pi * abs(y) ** 2 * config.array_efficiency / integral
        out["cascade"].append([h_ms[s] * h_su[s] for s in range(n_s)])
        out["direct"].append(direct)
        out["gains"].append(gain)
        out["rates"].append(config.bandwidth_hz * math.log2(1 + config.transmit_power_w * gain / noise))
    return out


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"steering": "none"},
        {"direct_blockage_db": 7.0, "array_efficiency": 0.8, "rician_factor": 0.5, "ris_spacing_wavelengths": 0.7},
        {"ris_rows": 1, "ris_cols": 1, "n_uavs": 1},
    ],
    ids=["defaults", "no-steering", "blockage-efficiency-rician", "single-element"],
)
def test_radio_slot_matches_an_independent_computation(rng: np.random.Generator, overrides: dict[str, object]) -> None:
    config = ScenarioConfig.from_kwargs(**{"n_uavs": 4, "ris_rows": 2, "ris_cols": 3, **overrides})
    scenario = Scenario(config)
    for trial in range(3):
        n, n_s = config.n_uavs, config.n_ris_elements
        uavs = np.column_stack([rng.uniform(1450, 1550, n), rng.uniform(1350, 1450, n), rng.uniform(60, 90, n)])
        currents = rng.uniform(0.2, 1.0, n)
        users = np.array(
            [[rng.uniform(1480, 1530), rng.uniform(1400, 1490)], [rng.uniform(1480, 1530), rng.uniform(1510, 1600)]]
        )
        split, phase_r, phase_t = rng.uniform(0, 1, n_s), rng.uniform(0, 2 * np.pi, n_s), rng.uniform(0, 2 * np.pi, n_s)
        seed = 1000 + trial
        slot = scenario.radio_slot(
            uavs, currents, users, GivenController(split, phase_r, phase_t), np.random.default_rng(seed)
        )
        expected = independent_slot(config, uavs, currents, users, split, phase_r, phase_t, seed)
        assert slot.normalising_integral == pytest.approx(expected["integral"], rel=1e-9)
        np.testing.assert_allclose(slot.problem.direct, expected["direct"], rtol=1e-9)
        np.testing.assert_allclose(slot.problem.cascade, expected["cascade"], rtol=1e-9)
        np.testing.assert_allclose(slot.gains, expected["gains"], rtol=1e-9)
        np.testing.assert_allclose(slot.rates_bps, expected["rates"], rtol=1e-9)
        assert slot.ris.objective == pytest.approx(sum(expected["rates"]), rel=1e-9)
        # The STAR-RIS problem's SNR scale turns |h_eff|^2 into the SNR: P_t 4 pi eta / (sigma^2 integral).
        assert slot.problem.snr_scale == pytest.approx(
            config.transmit_power_w
            * 4
            * np.pi
            * config.array_efficiency
            / (config.noise_power_w * slot.normalising_integral),
            rel=1e-12,
        )


def test_steered_array_factor_toward_the_ris_is_the_sum_of_currents(rng: np.random.Generator) -> None:
    """|h_MS,s| = (sum_m I_m) sqrt(rho) / d_MS for every element when the UVAA steers to the RIS."""
    config = ScenarioConfig(n_uavs=6, ris_rows=2, ris_cols=3, rician_factor=1e6)
    scenario = Scenario(config)
    uavs = np.column_stack([rng.uniform(1450, 1550, 6), rng.uniform(1350, 1450, 6), rng.uniform(60, 90, 6)])
    currents = rng.uniform(0, 1, 6)
    users = np.array([[1500.0, 1450.0], [1500.0, 1550.0]])
    slot = scenario.radio_slot(uavs, currents, users, GivenController(np.full(6, 0.5), np.zeros(6), np.zeros(6)), rng)
    d_ms = np.linalg.norm(uavs.mean(axis=0) - np.array(config.ris_center_m))
    d_su = np.linalg.norm(np.column_stack([users, np.zeros(2)]) - np.array(config.ris_center_m), axis=1)
    # With beta = 1e6 the RIS-user links are LoS up to a 1e-3 scattered part: |c_U,s| = |h_MS,s| sqrt(rho d_SU^-2.7).
    expected = currents.sum() * np.sqrt(config.reference_gain) / d_ms * np.sqrt(config.reference_gain * d_su**-2.7)
    np.testing.assert_allclose(np.abs(slot.problem.cascade), np.repeat(expected[:, None], 6, axis=1), rtol=5e-3)


def test_direct_blockage_scales_only_the_direct_links() -> None:
    uavs = np.array([[1460.0, 1440.0, 70.0], [1500.0, 1430.0, 80.0], [1530.0, 1445.0, 65.0]])
    users = np.array([[1500.0, 1450.0], [1510.0, 1560.0]])
    controller = GivenController(np.full(6, 0.5), np.zeros(6), np.zeros(6))
    slots = [
        Scenario(ScenarioConfig(n_uavs=3, ris_rows=2, ris_cols=3, direct_blockage_db=db)).radio_slot(
            uavs, np.ones(3), users, controller, np.random.default_rng(9)
        )
        for db in (0.0, 20.0)
    ]
    np.testing.assert_allclose(slots[1].problem.direct, 0.1 * slots[0].problem.direct, rtol=1e-12)
    np.testing.assert_array_equal(slots[1].problem.cascade, slots[0].problem.cascade)


def test_radio_slot_fading_statistics_over_many_slots() -> None:
    """Fixed geometry, T = 4000 slots: the mean powers of the drawn links against their analytic means.

    Direct links: |h_MU|^2 is exponential, SE = mean / sqrt(T). Cascade: |c_U,s|^2 / (|h_MS|^2 rho d^-alpha_r)
    has mean 1 and variance (1 + 2 beta) / (1 + beta)^2, averaged over N_S T independent draws. K and J
    direct fading are independent: |mean h_K conj(h_J)| / sqrt(P_K P_J) has SE 1 / sqrt(T).
    """
    config = ScenarioConfig(n_uavs=4, ris_rows=2, ris_cols=5)
    scenario = Scenario(config)
    uavs = np.array([[1470.0, 1440.0, 70.0], [1500.0, 1420.0, 80.0], [1530.0, 1445.0, 65.0], [1490.0, 1400.0, 88.0]])
    users = np.array([[1500.0, 1450.0], [1510.0, 1560.0]])
    controller = GivenController(np.full(10, 0.5), np.zeros(10), np.zeros(10))
    rng = np.random.default_rng(2024)
    slots = [scenario.radio_slot(uavs, np.ones(4), users, controller, rng) for _ in range(4000)]
    direct = np.array([s.problem.direct for s in slots])
    cascade = np.array([s.problem.cascade for s in slots])
    centre = uavs.mean(axis=0)
    user_points = np.column_stack([users, np.zeros(2)])
    ris_c = np.array(config.ris_center_m)
    rho, t = config.reference_gain, len(slots)
    # |AF| toward each user from the explicit sum with the steering phases (eq. 3).
    k = config.wavenumber_rad_m
    rel = uavs - centre
    u_ris = (ris_c - centre) / np.linalg.norm(ris_c - centre)
    af_users = []
    for user in user_points:
        u = (user - centre) / np.linalg.norm(user - centre)
        af_users.append(abs(sum(np.exp(1j * k * (p @ u - p @ u_ris)) for p in rel)))
    d_mu = np.linalg.norm(user_points - centre, axis=1)
    mean_direct = np.array(af_users) ** 2 * rho * d_mu**-config.path_loss_exponent_direct
    measured_direct = np.mean(np.abs(direct) ** 2, axis=0)
    assert np.all(np.abs(measured_direct - mean_direct) < 5 * mean_direct / np.sqrt(t))
    d_ms = np.linalg.norm(centre - ris_c)
    d_su = np.linalg.norm(user_points - ris_c, axis=1)
    h_ms_power = (4.0**2) * rho / d_ms**2  # sum of currents = 4, steered
    beta = config.rician_factor
    se = math.sqrt((1 + 2 * beta) / (1 + beta) ** 2 / (10 * t))
    for side in range(2):
        mean_power = h_ms_power * rho * d_su[side] ** -config.path_loss_exponent_ris_user
        normalised = np.abs(cascade[:, side, :]) ** 2 / mean_power
        assert abs(normalised.mean() - 1.0) < 5 * se
    correlation = abs(np.mean(direct[:, 0] * np.conj(direct[:, 1]))) / math.sqrt(mean_direct[0] * mean_direct[1])
    assert correlation < 5 / math.sqrt(t)


def _mean_rates(config: ScenarioConfig, controllers: dict[str, object], slots: int, seed: int) -> dict[str, float]:
    """docs/modelling.md sec. 7's set-up: UAVs steered, near the RIS-side edge (y in [1440, 1450]), x and z uniform,
    users at the centres of their regions, all currents 1."""
    scenario = Scenario(config)
    rng = np.random.default_rng(seed)
    users = np.array(
        [
            [np.mean(config.user_k_area_x_m), np.mean(config.user_k_area_y_m)],
            [np.mean(config.user_j_area_x_m), np.mean(config.user_j_area_y_m)],
        ]
    )
    n = config.n_uavs
    totals = dict.fromkeys(controllers, 0.0)
    for _ in range(slots):
        uavs = np.column_stack([rng.uniform(1450, 1550, n), rng.uniform(1440, 1450, n), rng.uniform(60, 90, n)])
        for name, controller in controllers.items():
            totals[name] += scenario.radio_slot(uavs, np.ones(n), users, controller, rng).rates_bps.sum()  # type: ignore[arg-type]
    return {name: total / slots / 1e6 for name, total in totals.items()}


def test_rate_scale_at_the_defaults_matches_reference_section_7() -> None:
    """About 3.5 Mbit/s with random phases (equal split) and 4.5 co-phased (optimised split); 60 -> 100
    elements adds about 18% co-phased. Tolerance 15% on the means, which average 300 slots of geometry and
    fading (their own run-to-run spread is a few per cent); the reference's numbers are rounded estimates."""
    base = ScenarioConfig()
    rates = _mean_rates(base, {"random": HalfSplitRandomPhases(), "cophase": CophaseController()}, 300, 0)
    assert rates["random"] == pytest.approx(3.5, rel=0.15)
    assert rates["cophase"] == pytest.approx(4.5, rel=0.15)
    larger = _mean_rates(base.replace(ris_rows=10), {"cophase": CophaseController()}, 300, 0)
    assert 1.05 < larger["cophase"] / rates["cophase"] < 1.35


def test_rate_grows_with_the_swarm_when_the_direct_path_is_blocked() -> None:
    """direct_blockage_db = 10: about 1.2, 1.5, 1.9 Mbit/s for 4, 8, 16 UAVs, co-phased (docs/modelling.md sec. 7)."""
    base = ScenarioConfig(direct_blockage_db=10.0)
    rates = [
        _mean_rates(base.replace(n_uavs=n), {"cophase": CophaseController()}, 200, 1)["cophase"] for n in (4, 8, 16)
    ]
    np.testing.assert_allclose(rates, [1.2, 1.5, 1.9], rtol=0.15)
    assert rates[0] < rates[1] < rates[2]


def test_cascade_gain_of_a_steered_line_formation_grows_as_the_uav_count() -> None:
    """Eqs. 11-12 with the direct links blocked: ``G_U = 4 pi eta |c_U . v|^2 / int |AF|^2`` with
    ``|AF(RIS)|^2 = N^2`` (steered) and ``int |AF|^2 = 4 pi N (1 + O(sinc(k d)))``, so the gain of
    ``toward_ris``'s line formation (2 m spacing along x) is proportional to ``N``. Same fading draws for every
    ``N`` (the slot draws ``2 (2 + 2 N_S)`` normals whatever ``N``), so the ratios are deterministic; the
    sinc coupling of 2 m neighbours (16 wavelengths) moves them by under 2%."""
    users = np.array([[1505.0, 1445.0], [1505.0, 1555.0]])
    controller = GivenController(np.full(6, 0.5), np.zeros(6), np.zeros(6))
    gains = {}
    for n in (4, 8, 16):
        config = ScenarioConfig(n_uavs=n, ris_rows=2, ris_cols=3, direct_blockage_db=100.0)
        formation = np.column_stack([1500.0 + 2.0 * (np.arange(n) - (n - 1) / 2), np.full(n, 1449.0), np.full(n, 61.0)])
        rng = np.random.default_rng(11)
        slots = [Scenario(config).radio_slot(formation, np.ones(n), users, controller, rng) for _ in range(50)]
        gains[n] = np.mean([slot.gains for slot in slots], axis=0)
    np.testing.assert_allclose(gains[8] / gains[4], 2.0, rtol=0.02)
    np.testing.assert_allclose(gains[16] / gains[8], 2.0, rtol=0.02)


def test_gains_are_invariant_to_a_common_scaling_of_the_currents(rng: np.random.Generator) -> None:
    """Eqs. 11-12 normalise by int |AF|^2: the total radiated power is P_t whatever the excitation scale."""
    config = ScenarioConfig(n_uavs=5, ris_rows=2, ris_cols=3)
    scenario = Scenario(config)
    uavs = np.column_stack([rng.uniform(1450, 1550, 5), rng.uniform(1350, 1450, 5), rng.uniform(60, 90, 5)])
    users = np.array([[1500.0, 1450.0], [1510.0, 1560.0]])
    currents = rng.uniform(0.2, 1.0, 5)
    controller = GivenController(rng.uniform(0, 1, 6), rng.uniform(0, 6, 6), rng.uniform(0, 6, 6))
    slots = [
        scenario.radio_slot(uavs, scale * currents, users, controller, np.random.default_rng(4)) for scale in (1.0, 0.3)
    ]
    np.testing.assert_allclose(slots[1].gains, slots[0].gains, rtol=1e-9)
    np.testing.assert_allclose(slots[1].rates_bps, slots[0].rates_bps, rtol=1e-9)
    assert slots[1].normalising_integral == pytest.approx(0.09 * slots[0].normalising_integral, rel=1e-12)
