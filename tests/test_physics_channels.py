"""Link models (eqs. 4, 6-10) against their statistics, and gains and rate (eqs. 11-13) by hand.

Statistical tolerances: means over ``n`` independent draws are checked within 5 standard errors,
with the standard error computed from the distribution's own variance (stated at each check).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from star_ris_uvaa.physics import channels, rate

N_DRAWS = 20_000
Z = 5.0  # tolerance in standard errors
RHO = (299_792_458.0 / 2.4e9 / (4 * np.pi)) ** 2


def test_complex_gaussian_is_circularly_symmetric_unit_power(rng: np.random.Generator) -> None:
    h = channels.sample_complex_gaussian(rng, (N_DRAWS,))
    assert h.shape == (N_DRAWS,) and h.dtype == np.complex128
    power = np.abs(h) ** 2
    # |h|^2 ~ Exp(1): mean 1, variance 1, so SE = 1 / sqrt(n).
    assert abs(power.mean() - 1.0) < Z / math.sqrt(N_DRAWS)
    # Re, Im ~ N(0, 1/2): mean SE sqrt(0.5 / n); sample variance SE sqrt(var(x^2) / n) = sqrt(0.5 / n).
    for part in (h.real, h.imag):
        assert abs(part.mean()) < Z * math.sqrt(0.5 / N_DRAWS)
        assert abs(np.mean(part**2) - 0.5) < Z * math.sqrt(0.5 / N_DRAWS)
    # Circular symmetry: E[h^2] = 0 (Re(h^2) = x^2 - y^2 has variance 1, Im(h^2) = 2xy variance 1).
    assert abs(np.mean(h**2)) < Z * math.sqrt(2.0 / N_DRAWS)
    assert stats.kstest(power, "expon").pvalue > 1e-4


def test_rayleigh_direct_channel_mean_power(rng: np.random.Generator) -> None:
    af = np.array([3.0 - 1.0j, 0.5 + 0.2j])
    distance = np.array([80.0, 140.0])
    for blockage_db in (0.0, 10.0):
        fading = channels.sample_complex_gaussian(rng, (N_DRAWS, 2))
        h = np.array([channels.uvaa_user_channel(af, distance, RHO, 3.6, f, blockage_db) for f in fading[:2000]])
        h_all = channels.uvaa_user_channel(af[None], distance[None], RHO, 3.6, fading, blockage_db)
        np.testing.assert_allclose(h_all[:2000], h, rtol=1e-12)
        mean_power = np.abs(af) ** 2 * RHO * distance**-3.6 * 10 ** (-blockage_db / 10)
        # |h|^2 is exponential with mean P: SE = P / sqrt(n).
        measured = np.mean(np.abs(h_all) ** 2, axis=0)
        assert np.all(np.abs(measured - mean_power) < Z * mean_power / math.sqrt(N_DRAWS))
        # The deterministic part is exact: h / h~ = AF sqrt(rho d^-alpha_d) 10^(-L/20).
        deterministic = af * np.sqrt(RHO * distance**-3.6) * 10 ** (-blockage_db / 20)
        np.testing.assert_allclose(h_all / fading, np.broadcast_to(deterministic, fading.shape), rtol=1e-12)


@pytest.mark.parametrize("beta", [0.0, 3.0, 10.0])
def test_rician_ris_user_channel_mean_power_and_los_mean(rng: np.random.Generator, beta: float) -> None:
    n_elements = 4
    distance = np.array([60.0, 95.0])
    los = np.exp(1j * rng.uniform(0, 2 * np.pi, (2, n_elements)))
    nlos = channels.sample_complex_gaussian(rng, (N_DRAWS, 2, n_elements))
    h = np.stack([channels.ris_user_channel(distance, RHO, 2.7, beta, los, draw) for draw in nlos[:200]])
    mean_power = RHO * distance**-2.7  # E |h_SU,s|^2 = rho d^-alpha_r for every beta
    # Vectorised over the draws by linearity (the function is affine in nlos):
    amp = np.sqrt(mean_power)[None, :, None]
    h_all = amp * (np.sqrt(beta / (1 + beta)) * los[None] + np.sqrt(1 / (1 + beta)) * nlos)
    np.testing.assert_allclose(h_all[:200], h, rtol=1e-12)
    # |h|^2 / P has mean 1 and variance (1 + 2 beta) / (1 + beta)^2 (Rician power).
    se = math.sqrt((1 + 2 * beta) / (1 + beta) ** 2 / N_DRAWS)
    measured = np.mean(np.abs(h_all) ** 2, axis=0) / mean_power[:, None]
    assert np.all(np.abs(measured - 1.0) < Z * se)
    # E[h] = sqrt(P beta / (1 + beta)) h^LoS; each component of the mean has SE sqrt(P / (2 (1 + beta) n)).
    expected_mean = np.sqrt(mean_power)[:, None] * math.sqrt(beta / (1 + beta)) * los
    se_mean = np.sqrt(mean_power / (2 * (1 + beta) * N_DRAWS))[:, None]
    error = h_all.mean(axis=0) - expected_mean
    assert np.all(np.abs(error.real) < Z * se_mean) and np.all(np.abs(error.imag) < Z * se_mean)


def test_rician_with_huge_factor_is_the_los_response() -> None:
    los = np.exp(1j * np.array([[0.1, 0.7], [2.0, -1.0]]))
    nlos = np.ones((2, 2), complex)
    h = channels.ris_user_channel(np.array([10.0, 20.0]), RHO, 2.0, 1e12, los, nlos)
    np.testing.assert_allclose(h, np.sqrt(RHO) / np.array([10.0, 20.0])[:, None] * los, rtol=1e-5)


def test_uvaa_ris_los_channel_and_path_amplitude() -> None:
    response = np.exp(1j * np.array([0.0, 0.4, -2.0]))
    h = channels.uvaa_ris_channel(5.0 + 0j, 120.0, RHO, response)
    np.testing.assert_allclose(np.abs(h), np.full(3, 5.0 * math.sqrt(RHO) / 120.0), rtol=1e-12)  # sqrt(rho d^-2)
    np.testing.assert_allclose(h / h[0], response, rtol=1e-12)
    assert channels.path_amplitude(RHO, 100.0, 2.7) == pytest.approx(math.sqrt(RHO * 100.0**-2.7), rel=1e-12)
    np.testing.assert_allclose(channels.path_amplitude(1.0, np.array([1.0, 4.0]), 2.0), [1.0, 0.25])


def test_received_signal_gains_and_rates_by_hand() -> None:
    """Eqs. 11-13 for a two-element RIS, written out term by term."""
    h_ms = np.array([1 + 1j, 2 - 0.5j])
    h_su = np.array([[0.5 + 0j, 1j], [1 - 1j, -1 + 0j]])  # rows: K user, J user
    theta = np.array([[0.6 * np.exp(0.3j), 0.8 * np.exp(-1.2j)], [0.8 * np.exp(2.0j), 0.6 * np.exp(0.5j)]])
    direct = np.array([0.1 - 0.2j, -0.3 + 0.05j])
    cascade = rate.cascade_coefficients(h_ms, h_su)
    np.testing.assert_allclose(
        cascade, [[h_ms[0] * h_su[0, 0], h_ms[1] * h_su[0, 1]], [h_ms[0] * h_su[1, 0], h_ms[1] * h_su[1, 1]]]
    )
    received = rate.received_amplitudes(cascade, theta, direct)
    y_k = h_ms[0] * theta[0, 0] * h_su[0, 0] + h_ms[1] * theta[0, 1] * h_su[0, 1] + direct[0]
    y_j = h_ms[0] * theta[1, 0] * h_su[1, 0] + h_ms[1] * theta[1, 1] * h_su[1, 1] + direct[1]
    np.testing.assert_allclose(received, [y_k, y_j], rtol=1e-14)
    integral, eta = 7.5, 0.9
    gains = rate.beamforming_gains(received, integral, eta)
    np.testing.assert_allclose(
        gains, [4 * np.pi * abs(y_k) ** 2 * eta / integral, 4 * np.pi * abs(y_j) ** 2 * eta / integral], rtol=1e-14
    )
    np.testing.assert_array_equal(rate.beamforming_gains(received, 0.0), [0.0, 0.0])
    # SNR 1 gives B bit/s and SNR 3 gives 2 B bit/s.
    bandwidth, noise = 2e6, 1e-12
    snr_gains = np.array([1.0, 3.0]) * noise / 0.1
    np.testing.assert_allclose(
        rate.user_rates(snr_gains, 0.1, noise, bandwidth), [bandwidth, 2 * bandwidth], rtol=1e-12
    )
    assert rate.sum_rate(snr_gains, 0.1, noise, bandwidth) == pytest.approx(3 * bandwidth, rel=1e-12)
    expected = sum(bandwidth * math.log2(1 + 0.1 * g / noise) for g in gains)
    assert rate.sum_rate(gains, 0.1, noise, bandwidth) == pytest.approx(expected, rel=1e-12)
