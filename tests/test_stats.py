"""experiments.stats (rliable) against scipy on synthetic data.

The point estimates must agree exactly (IQM = scipy's 25 % trimmed mean). The CIs are Monte-Carlo
estimates of the same percentile-bootstrap quantiles, drawn from independent generators here, so they
agree up to Monte-Carlo error. With B resamples, the 2.5 % quantile of a bootstrap distribution of
spread s_b is estimated with a std of sqrt(0.025 * 0.975 / B) / phi(1.96) * s_b = 0.019 s_b for
B = 20,000, and the difference of two independent estimates has a std of 0.027 s_b. The data below have
s_b <= 0.25 (the mean of 20 unit normals: 0.22; the gain of two means: about 0.25), so the tolerance,
0.03 on each bound, is at least 4.5 of those standard deviations, and 3-5 % of the CI widths.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import scipy.stats
from rliable import metrics

from experiments import stats

REPS = 20_000
TOLERANCE = 0.03


def scipy_ci(samples: tuple[np.ndarray, ...], statistic: Any) -> tuple[float, float]:
    result = scipy.stats.bootstrap(
        samples,
        statistic,
        n_resamples=REPS,
        method="percentile",
        vectorized=True,
        paired=False,
        random_state=np.random.default_rng(12345),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def pooled_mean(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(np.concatenate(samples, axis=axis), axis=axis)


def pooled_iqm(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(scipy.stats.trim_mean(np.concatenate(samples, axis=axis), 0.25, axis=axis))


def test_iqm_is_the_25_percent_trimmed_mean(rng: np.random.Generator) -> None:
    scores = rng.normal(size=(7, 5))
    assert stats.iqm(scores) == pytest.approx(float(scipy.stats.trim_mean(scores.ravel(), 0.25)), rel=1e-12)
    for size in (1, 2, 3, 4, 9, 35):  # the direct IQM is rliable's aggregate_iqm
        values = rng.normal(size=size)
        assert stats.iqm(values) == pytest.approx(float(metrics.aggregate_iqm(values)), rel=1e-12)
    result = stats.interval(scores, reps=100)
    assert result["iqm"] == pytest.approx(stats.iqm(scores), rel=1e-12)
    assert result["mean"] == pytest.approx(float(scores.mean()), rel=1e-12)
    assert (result["runs"], result["tasks"]) == (7, 5)


def test_one_task_ci_matches_scipy_bootstrap(rng: np.random.Generator) -> None:
    scores = rng.normal(0.0, 1.0, size=20)
    result = stats.interval(scores, reps=REPS, seed=3)
    for key, statistic in (("mean", pooled_mean), ("iqm", pooled_iqm)):
        low, high = scipy_ci((scores,), statistic)
        assert result[f"{key}_low"] == pytest.approx(low, abs=TOLERANCE)
        assert result[f"{key}_high"] == pytest.approx(high, abs=TOLERANCE)
        assert high - low > 0.6


def test_stratified_ci_resamples_runs_within_each_task_as_scipy_does_per_sample(rng: np.random.Generator) -> None:
    """rliable's stratified bootstrap = scipy's multi-sample bootstrap, one sample (stratum) per task column."""
    scores = rng.normal(0.0, 1.0, size=(12, 3)) + np.array([0.0, 5.0, -3.0])
    result = stats.interval(scores, reps=REPS, seed=4)
    columns = tuple(scores[:, task] for task in range(scores.shape[1]))
    for key, statistic in (("mean", pooled_mean), ("iqm", pooled_iqm)):
        low, high = scipy_ci(columns, statistic)
        assert result[f"{key}_low"] == pytest.approx(low, abs=TOLERANCE)
        assert result[f"{key}_high"] == pytest.approx(high, abs=TOLERANCE)
    # an iid bootstrap over all 36 values would be wider: the task offsets are not resampled
    iid_low, iid_high = scipy_ci((scores.ravel(),), pooled_mean)
    assert result["mean_high"] - result["mean_low"] < 0.8 * (iid_high - iid_low)


def test_relative_gain_ci_matches_scipy_two_sample_bootstrap(rng: np.random.Generator) -> None:
    a, b = rng.normal(3.0, 1.0, size=15), rng.normal(2.0, 1.0, size=10)
    result = stats.difference_interval(a, b, reps=REPS)
    assert result["value"] == pytest.approx(a.mean() / b.mean() - 1.0, rel=1e-12)

    def gain(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        return (np.mean(x, axis=axis) - np.mean(y, axis=axis)) / np.abs(np.mean(y, axis=axis))

    low, high = scipy_ci((a, b), gain)
    # the gain's bootstrap spread is about 0.25, a ratio's std; 0.03 is still over 4 MC standard deviations
    assert result["low"] == pytest.approx(low, abs=TOLERANCE)
    assert result["high"] == pytest.approx(high, abs=TOLERANCE)


def test_bootstrap_is_seeded_and_leaves_the_global_generator_alone(rng: np.random.Generator) -> None:
    scores = rng.normal(size=(4, 3))
    np.random.seed(99)  # noqa: NPY002
    state = np.random.get_state()  # noqa: NPY002
    first, second = stats.interval(scores, reps=200), stats.interval(scores, reps=200)
    assert first == second
    assert stats.interval(scores, reps=200, seed=1) != first
    after = np.random.get_state()  # noqa: NPY002
    assert all(np.array_equal(x, y) for x, y in zip(state, after))
    single = stats.interval(scores[:1], reps=200)  # one seed: nothing to resample
    assert single["mean_low"] == single["mean"] == single["mean_high"]


def test_performance_profile_is_the_fraction_above_each_threshold(rng: np.random.Generator) -> None:
    scores = {"a": rng.normal(0.0, 1.0, size=(5, 4)), "b": rng.normal(1.0, 1.0, size=(5, 4))}
    result = stats.performance_profiles(scores, n_taus=11, reps=200)
    taus = np.asarray(result["tau"])
    assert taus[0] == min(v.min() for v in scores.values()) and taus[-1] == max(v.max() for v in scores.values())
    for label, values in scores.items():
        profile = result["profiles"][label]
        np.testing.assert_allclose(profile["profile"], [(values > tau).mean() for tau in taus])
        assert np.all(np.asarray(profile["low"]) <= np.asarray(profile["profile"]) + 1e-12)
        assert np.all(np.asarray(profile["high"]) >= np.asarray(profile["profile"]) - 1e-12)


def test_curve_band_is_the_mean_over_seeds_with_a_band_per_point(rng: np.random.Generator) -> None:
    curves = rng.normal(size=(4, 30)) + np.linspace(0.0, 10.0, 30)
    band = stats.curve_band(curves, reps=500)
    np.testing.assert_allclose(band["mean"], curves.mean(axis=0))
    assert all(lo <= m <= hi for lo, m, hi in zip(band["low"], band["mean"], band["high"]))
    assert np.all(np.asarray(band["low"]) >= curves.min(axis=0) - 1e-12)
