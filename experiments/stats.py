"""Statistics over seeds with rliable: interquartile means, stratified bootstrap CIs, performance profiles.

A configuration's scores form rliable's ``(runs, tasks)`` matrix: one row per training seed, one column per
evaluation episode (the env seeds ``100000 ..`` every policy is evaluated on, the strata). The point
estimates are the interquartile mean (IQM, 25 % trimmed mean of all entries) and the mean; the 95 % CIs
are rliable's stratified percentile bootstrap, resampling the seeds within each evaluation episode
(``get_interval_estimates``). A statistic of two configurations (a difference, a relative gain) resamples
the seeds of each independently (rliable's ``StratifiedIndependentBootstrap``). Performance profiles are
rliable's score distributions (fraction of runs x episodes above each threshold) with their CIs.

rliable draws its resamples from NumPy's global generator: every function here seeds it (``seed``,
default 0, so a report is reproducible) and puts the caller's generator state back afterwards. With a
single seed the CIs collapse to the point estimate: the bootstrap over seeds has nothing to resample.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np

#: Metrics of the result files aggregated by :func:`summarise_results` (final evaluation means).
METRICS = ("episode_reward", "rate_mbps", "energy_kj", "qos_rate")
#: Bootstrap resamples when a function is given none (rliable's default is 50,000; 2,000 keeps the
#: Monte-Carlo error of a 95 % CI bound near 2 % of the bootstrap spread). ``--reps`` of the report sets it.
REPS = 2000


@contextlib.contextmanager
def _seeded(seed: int) -> Iterator[None]:
    state = np.random.get_state()  # noqa: NPY002 - rliable resamples with the global generator
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _rly() -> Any:
    from rliable import library

    return library


def _estimates(
    score_dict: Mapping[str, Any], func: Callable[..., np.ndarray], reps: int | None, seed: int, size: float
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's ``get_interval_estimates`` (percentile CIs), seeded, with :data:`REPS` when ``reps`` is None."""
    with _seeded(seed):
        return _rly().get_interval_estimates(  # type: ignore[no-any-return]
            score_dict, func, reps=REPS if reps is None else reps, confidence_interval_size=size
        )


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of every entry: rliable's ``aggregate_iqm`` (scipy's 25 % ``trim_mean``), computed
    directly, as the bootstrap calls it thousands of times (scipy's wrapper costs 0.3 ms a call)."""
    values = np.sort(np.asarray(scores, dtype=float), axis=None)
    cut = int(0.25 * values.size)
    return float(np.mean(values[cut : values.size - cut]))


def score_matrix(results: Sequence[Mapping[str, Any]], metric: str) -> np.ndarray:
    """``(seeds, evaluation episodes)`` of ``metric`` from the result files of one configuration.

    Episodes are aligned by env seed and cut to the seeds every file has.
    """
    rows = [{int(e["seed"]): float(e[metric]) for e in result["episodes"] if metric in e} for result in results]
    common = sorted(set.intersection(*(set(row) for row in rows))) if rows else []
    return np.array([[row[seed] for seed in common] for row in rows], dtype=float).reshape(len(rows), len(common))


def interval(scores: np.ndarray, reps: int | None = None, seed: int = 0, size: float = 0.95) -> dict[str, float]:
    """IQM and mean of a ``(runs, tasks)`` matrix (or ``(runs,)`` vector) with stratified bootstrap CIs.

    :return: ``iqm``, ``iqm_low``, ``iqm_high``, ``mean``, ``mean_low``, ``mean_high``, ``runs``, ``tasks``.
    """
    data = np.asarray(scores, dtype=float)
    data = data[:, None] if data.ndim == 1 else data
    if data.size == 0:
        raise ValueError("no scores to aggregate")

    def both(x: np.ndarray) -> np.ndarray:
        return np.array([iqm(x), float(np.mean(x))])

    points, cis = _estimates({"x": data}, both, reps, seed, size)
    point, ci = points["x"], cis["x"]
    return {
        "iqm": float(point[0]),
        "iqm_low": float(ci[0, 0]),
        "iqm_high": float(ci[1, 0]),
        "mean": float(point[1]),
        "mean_low": float(ci[0, 1]),
        "mean_high": float(ci[1, 1]),
        "runs": int(data.shape[0]),
        "tasks": int(data.shape[1]),
    }


def relative_gain(a: np.ndarray, b: np.ndarray) -> float:
    """``mean(a) / mean(b) - 1`` relative to ``|mean(b)|`` (so a gain stays positive for negative rewards)."""
    return float((np.mean(a) - np.mean(b)) / abs(np.mean(b)))


def difference_interval(
    a: np.ndarray,
    b: np.ndarray,
    statistic: Callable[[np.ndarray, np.ndarray], float] = relative_gain,
    reps: int | None = None,
    seed: int = 0,
    size: float = 0.95,
) -> dict[str, float]:
    """A statistic of two configurations (default :func:`relative_gain`) with a CI from independent
    stratified resampling of each one's runs (seeds).

    :param a: ``(runs_a, tasks)`` scores (or ``(runs_a,)``).
    :param b: ``(runs_b, tasks)`` scores, same tasks.
    :return: ``value``, ``low``, ``high``.
    """
    x, y = (np.asarray(v, dtype=float) for v in (a, b))
    x, y = (v[:, None] if v.ndim == 1 else v for v in (x, y))

    def func(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.array([statistic(p, q)])

    points, cis = _estimates({"d": [x, y]}, func, reps, seed, size)
    return {"value": float(points["d"][0]), "low": float(cis["d"][0, 0]), "high": float(cis["d"][1, 0])}


def curve_band(
    curves: np.ndarray, reps: int | None = None, seed: int = 0, size: float = 0.95
) -> dict[str, list[float]]:
    """Per-point mean over seeds of ``(seeds, points)`` curves, with a bootstrap CI over seeds at each point."""
    data = np.asarray(curves, dtype=float)

    def column_means(x: np.ndarray) -> np.ndarray:
        return np.asarray(np.mean(x, axis=0))

    points, cis = _estimates({"c": data}, column_means, reps, seed, size)
    return {"mean": points["c"].tolist(), "low": cis["c"][0].tolist(), "high": cis["c"][1].tolist()}


def performance_profiles(
    score_dict: Mapping[str, np.ndarray], n_taus: int = 51, reps: int | None = None, seed: int = 0
) -> dict[str, Any]:
    """rliable score distributions: per configuration, the fraction of runs x episodes above each threshold.

    :param score_dict: label -> ``(runs, tasks)`` scores (same tasks for all).
    :return: ``tau`` (thresholds over the pooled range) and per label ``profile``, ``low``, ``high``.
    """
    pooled = np.concatenate([np.ravel(v) for v in score_dict.values()])
    taus = np.linspace(float(pooled.min()), float(pooled.max()), n_taus)
    with _seeded(seed):
        profiles, cis = _rly().create_performance_profile(dict(score_dict), taus, reps=REPS if reps is None else reps)
    return {
        "tau": taus.tolist(),
        "profiles": {
            label: {
                "profile": np.asarray(profiles[label]).tolist(),
                "low": cis[label][0].tolist(),
                "high": cis[label][1].tolist(),
            }
            for label in score_dict
        },
    }


def group_results(results: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """Result files by configuration label (in first-seen order), each list sorted by seed."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for result in results:
        groups.setdefault(str(result["label"]), []).append(result)
    return {label: sorted(items, key=lambda r: int(r["spec"]["seed"])) for label, items in groups.items()}


def summarise_results(
    experiment: str, results: Sequence[Mapping[str, Any]], reps: int | None = None
) -> dict[str, dict[str, Any]]:
    """Per configuration: algorithm, swept value, seeds, budget, and :func:`interval` of each of :data:`METRICS`.

    :param experiment: a :data:`experiments.sweep_specs.EXPERIMENTS` key (reads the swept value back);
        any other name gives ``value`` None.
    :param results: result files (``run_trial``'s dicts).
    """
    from experiments.sweep_specs import EXPERIMENTS

    registry = EXPERIMENTS.get(experiment)
    summary: dict[str, dict[str, Any]] = {}
    for label, items in group_results(results).items():
        spec = items[0]["spec"]
        entry: dict[str, Any] = {
            "algo": spec["algo"],
            "value": registry.value_of(spec) if registry else None,
            "seeds": [int(r["spec"]["seed"]) for r in items],
            "timesteps": int(spec["timesteps"]),
            "train_seconds": [float(r.get("train_seconds", 0.0)) for r in items],
            "commits": sorted({str(r.get("commit", "unknown")) for r in items}),
        }
        for metric in METRICS:
            scores = score_matrix(items, metric)
            if scores.size:
                entry[metric] = interval(scores, reps=reps)
        summary[label] = entry
    return summary
