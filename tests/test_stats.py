"""experiments.stats against scipy, against theory, and on the committed case where the unit matters.

The t-intervals and Welch's test are closed forms: they must equal scipy's to float precision. The
bootstrap CIs are Monte-Carlo estimates of the same percentile-bootstrap quantiles as scipy's, drawn from
independent generators, so they agree up to Monte-Carlo error: with B resamples the 2.5 % quantile of a
bootstrap distribution of spread s_b has a std of sqrt(0.025 * 0.975 / B) / phi(1.96) * s_b = 0.019 s_b for
B = 20,000, and the difference of two independent estimates a std of 0.027 s_b. The data below have
s_b <= 0.25, so the tolerance, 0.03 on each bound, is at least 4.5 of those standard deviations.

Coverage: over K simulated experiments a 95 % interval's coverage is binomial, std sqrt(0.95 * 0.05 / K)
= 0.0049 for K = 2,000; the tolerance 0.02 is four of those.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.stats
from rliable import library, metrics

from experiments import stats
from experiments.result_files import read_result

REPS = 20_000
TOLERANCE = 0.03
ROOT = Path(__file__).resolve().parent.parent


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


def test_the_seed_is_the_unit_episodes_are_averaged_within_it(rng: np.random.Generator) -> None:
    """Seeds far apart, episodes close to their seed's mean: the interval is over the 4 seed means (n = 4),
    equal to scipy's t-interval of them, and much wider than the old computation that passed the (seeds x
    episodes) matrix to rliable as (runs x tasks), resampling seeds within each episode."""
    seed_effect = np.array([-30.0, -5.0, 10.0, 40.0])
    scores = 400.0 + seed_effect[:, None] + rng.normal(0.0, 2.0, size=(4, 10))
    result = stats.interval(scores, reps=REPS)
    means = scores.mean(axis=1)
    assert result["n"] == 4 and result["values"] == pytest.approx(means.tolist(), rel=1e-12)
    assert result["mean"] == pytest.approx(means.mean(), rel=1e-12)
    assert result["std"] == pytest.approx(float(np.std(means, ddof=1)), rel=1e-12)
    low, high = scipy.stats.ttest_1samp(means, 0.0).confidence_interval(0.95)
    assert (result["t_low"], result["t_high"]) == pytest.approx((low, high), rel=1e-12)
    with stats._seeded(0):
        _, old = library.get_interval_estimates({"x": scores}, lambda x: np.array([np.mean(x)]), reps=2000)
    old_width = float(old["x"][1, 0] - old["x"][0, 0])
    assert result["t_high"] - result["t_low"] > 5 * old_width
    assert result["mean_high"] - result["mean_low"] > 2 * old_width


def test_the_bootstrap_over_seeds_matches_scipy(rng: np.random.Generator) -> None:
    units = rng.normal(0.0, 1.0, size=20)
    result = stats.interval(units, reps=REPS, seed=3)
    for key, statistic in (("mean", pooled_mean), ("iqm", pooled_iqm)):
        low, high = scipy_ci((units,), statistic)
        assert result[f"{key}_low"] == pytest.approx(low, abs=TOLERANCE)
        assert result[f"{key}_high"] == pytest.approx(high, abs=TOLERANCE)
        assert high - low > 0.6


def test_the_committed_hmcd_runs_give_the_interval_over_their_three_seeds() -> None:
    """The known case: HMCD's three 50,000-slot seeds (results/convergence) score 410.15, 390.39 and 428.94;
    their t-interval is [361.95, 457.71] (scipy's t quantile on 2 degrees of freedom, computed apart)."""
    files = [ROOT / "results" / "convergence" / "hmcd" / f"seed_{seed}" / "result.json" for seed in (0, 1, 2)]
    results = [read_result(path) for path in files]
    result = stats.interval(stats.units(results, "episode_reward"))
    assert result["n"] == 3
    assert result["values"] == pytest.approx([410.1548, 390.3918, 428.9367], abs=1e-3)
    assert (result["t_low"], result["t_high"]) == pytest.approx((361.947, 457.708), abs=1e-3)


def test_welch_matches_scipy_and_the_gain_interval_covers(rng: np.random.Generator) -> None:
    a, b = rng.normal(3.0, 1.0, size=6), rng.normal(2.0, 0.5, size=5)
    test = stats.welch(a, b)
    reference = scipy.stats.ttest_ind(a, b, equal_var=False)
    assert test["p"] == pytest.approx(float(reference.pvalue), rel=1e-10)
    ci = reference.confidence_interval(0.95)
    assert (test["low"], test["high"]) == pytest.approx((ci.low, ci.high), rel=1e-10)
    result = stats.difference_interval(a, b, stats.absolute_difference, reps=200)
    assert (result["t_low"], result["t_high"]) == pytest.approx((ci.low, ci.high), rel=1e-10)
    assert result["p"] == pytest.approx(float(reference.pvalue), rel=1e-10)
    assert (result["n_a"], result["n_b"]) == (6, 5)


def test_t_intervals_cover_at_their_level(rng: np.random.Generator) -> None:
    """5 seeds whose means spread with sd 10 around 400 (plus 10 episodes of sd 30 each): the t-interval of
    the mean covers 400 in 95 % of 2,000 experiments; the delta-method gain interval of two such
    configurations (true gain 0.1) covers it in about 95 % too (it is approximate: tolerance 0.03)."""
    experiments = 2000
    seeds = 400.0 + rng.normal(0.0, 10.0, size=(experiments, 5))
    scores = seeds[:, :, None] + rng.normal(0.0, 30.0, size=(experiments, 5, 10))
    means = scores.mean(axis=2)
    covered = [low <= 400.0 <= high for low, high in (stats.t_interval(row) for row in means)]
    assert np.mean(covered) == pytest.approx(0.95, abs=0.02)
    other = 440.0 + rng.normal(0.0, 10.0, size=(experiments, 5))
    gains = [stats.gain_t_interval(x, y) for x, y in zip(other, seeds)]
    assert np.mean([low <= 0.1 <= high for low, high in gains]) == pytest.approx(0.95, abs=0.03)


def test_relative_gain_bootstrap_matches_scipy_two_sample_bootstrap(rng: np.random.Generator) -> None:
    a, b = rng.normal(3.0, 1.0, size=15), rng.normal(2.0, 1.0, size=10)
    result = stats.difference_interval(a, b, reps=REPS)
    assert result["value"] == pytest.approx(a.mean() / b.mean() - 1.0, rel=1e-12)

    def gain(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        return (np.mean(x, axis=axis) - np.mean(y, axis=axis)) / np.abs(np.mean(y, axis=axis))

    low, high = scipy_ci((a, b), gain)
    assert result["low"] == pytest.approx(low, abs=TOLERANCE)
    assert result["high"] == pytest.approx(high, abs=TOLERANCE)
    assert result["t_low"] < result["value"] < result["t_high"]


def test_bootstrap_is_seeded_and_leaves_the_global_generator_alone(rng: np.random.Generator) -> None:
    scores = rng.normal(size=(4, 3))
    np.random.seed(99)  # noqa: NPY002
    state = np.random.get_state()  # noqa: NPY002
    first, second = stats.interval(scores, reps=200), stats.interval(scores, reps=200)
    assert first == second
    assert stats.interval(scores, reps=200, seed=1) != first
    after = np.random.get_state()  # noqa: NPY002
    assert all(np.array_equal(x, y) for x, y in zip(state, after))
    single = stats.interval(scores[:1], reps=200)  # one seed: nothing to resample, no t-interval
    assert single["mean_low"] == single["mean"] == single["mean_high"] and single["n"] == 1
    assert np.isnan(single["t_low"]) and np.isnan(single["t_high"])


def test_bad_scores_are_refused() -> None:
    with pytest.raises(ValueError, match="no scores"):
        stats.interval(np.zeros(0))
    with pytest.raises(ValueError, match="finite"):
        stats.interval(np.array([1.0, np.nan, 2.0]))
    with pytest.raises(ValueError, match="shape"):
        stats.interval(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="unit must be one of"):
        stats.units([], "episode_reward", unit="episodes")


def test_units_are_seeds_or_episodes() -> None:
    results = [
        {"episodes": [{"seed": 1, "r": 1.0}, {"seed": 2, "r": 3.0}, {"seed": 3, "r": 5.0}]},
        {"episodes": [{"seed": 2, "r": 7.0}, {"seed": 1, "r": 5.0}]},  # env seed 3 missing: cut everywhere
    ]
    np.testing.assert_allclose(stats.units(results, "r"), [2.0, 6.0])
    np.testing.assert_allclose(stats.units(results, "r", unit="episode"), [3.0, 5.0])


def test_performance_profile_is_the_fraction_of_seeds_above_each_threshold(rng: np.random.Generator) -> None:
    scores = {"a": rng.normal(0.0, 1.0, size=8), "b": rng.normal(1.0, 1.0, size=8)}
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
