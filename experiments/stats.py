"""Statistics with the independent run as the unit: rliable bootstrap CIs and t-intervals beside them.

This follows the cooperative-MARL evaluation protocol of Gorsane et al. (NeurIPS 2022): a learner's unit of
evidence is the **training seed** (one independent training run). Its evaluation episodes (the env seeds
``100000 ..`` that every policy is evaluated on) are nested in it: they are averaged within the seed first,
so each seed gives one score. Point estimates and 95 % CIs are then taken over those per-seed scores:

- rliable's percentile bootstrap over the units (``get_interval_estimates`` on a ``(units, 1)`` matrix: one
  task, so the stratified bootstrap is the plain bootstrap over runs), for the mean and the interquartile
  mean (IQM, 25 % trimmed mean);
- beside it, while ``n`` is small, Student's t-interval of the mean (a bootstrap over 3-5 values is too
  narrow: it cannot see spread beyond the values drawn).

Every configuration is evaluated on the same fixed evaluation episodes, so a CI over seeds is
conditional on them: it says how much another training run would differ on these episodes. Random's seed
is its action seed; the scripted references are deterministic, so their seeds agree and their CI is a
point. A claim about the env's episode distribution made from policies without training (energy grows with
N_M, for any policy) takes the evaluation episode as its unit instead (:func:`units`, ``unit="episode"``).

Differences of two configurations (:func:`difference_interval`) resample the units of each independently
(rliable's ``StratifiedIndependentBootstrap``) and give Welch's t-interval and p-value of the difference of
means beside the bootstrap; a relative gain's t-interval is the delta method's, with Welch-Satterthwaite
degrees of freedom. Nothing is paired: two training runs with the same seed number are independent runs.
Where the design does pair (two policies on the same evaluation episodes of one trained model,
``make train``), :func:`experiments.evaluation.paired_difference` pairs by env seed, and its CI covers that
one model's episodes, not another training run.

The protocol asks for 10 runs; this project asks for at least :data:`MIN_SEEDS` per configuration before
a claim is judged (:mod:`experiments.verdicts`). id-marl-eval, the protocol's reference aggregation, wraps
rliable for its own JSON log format and pins pandas 1.4 and neptune, which this project's stack cannot
install beside pandas 2; the aggregation here calls rliable directly in the same way (one score per run and
task, IQM, stratified percentile bootstrap).

rliable draws its resamples from NumPy's global generator: every function here seeds it (``seed``, default
0, so a report is reproducible) and puts the caller's generator state back afterwards. With one unit a CI
collapses to the point estimate (bootstrap) or is undefined (NaN, t-interval).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.stats

#: Metrics of the result files aggregated by :func:`summarise_results` (final evaluation means).
METRICS = ("episode_reward", "rate_mbps", "energy_kj", "qos_rate")
#: Bootstrap resamples when a function is given none (rliable's default is 50,000; 2,000 keeps the
#: Monte-Carlo error of a 95 % CI bound near 2 % of the bootstrap spread). ``--reps`` of the report sets it.
REPS = 2000
#: Independent training runs a trained configuration needs before a claim about it is judged.
MIN_SEEDS = 5
#: Confidence level of every interval.
LEVEL = 0.95
#: What :func:`units` may average over.
UNITS = ("seed", "episode")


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

    Episodes are aligned by env seed and cut to the env seeds every file has.
    """
    rows = [{int(e["seed"]): float(e[metric]) for e in result["episodes"] if metric in e} for result in results]
    common = sorted(set.intersection(*(set(row) for row in rows))) if rows else []
    return np.array([[row[seed] for seed in common] for row in rows], dtype=float).reshape(len(rows), len(common))


def units(results: Sequence[Mapping[str, Any]], metric: str, unit: str = "seed") -> np.ndarray:
    """One score per unit of evidence, shape ``(n,)``: per seed (``unit="seed"``: the mean over that file's
    evaluation episodes), or per evaluation episode (``unit="episode"``: the mean over the seeds, for a
    claim about the env's episode distribution made from policies without training)."""
    if unit not in UNITS:
        raise ValueError(f"unit must be one of {UNITS}, got {unit!r}")
    matrix = score_matrix(results, metric)
    if matrix.size == 0:
        return np.zeros(0)
    return matrix.mean(axis=1) if unit == "seed" else matrix.mean(axis=0)


def _as_units(scores: np.ndarray) -> np.ndarray:
    """A ``(units,)`` vector; a ``(seeds, episodes)`` matrix is averaged over episodes first (nested)."""
    data = np.asarray(scores, dtype=float)
    if data.ndim == 2:
        data = data.mean(axis=1)
    if data.ndim != 1:
        raise ValueError(f"scores must be (units,) or (seeds, episodes), got shape {np.shape(scores)}")
    if data.size == 0:
        raise ValueError("no scores to aggregate")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"scores must be finite, got {data.tolist()}")
    return data


def t_interval(values: np.ndarray, size: float = LEVEL) -> tuple[float, float]:
    """Student's t-interval of the mean of ``values`` ``(n,)`` (NaN for ``n < 2``)."""
    data = np.asarray(values, dtype=float)
    if data.size < 2:
        return math.nan, math.nan
    half = float(scipy.stats.t.ppf(0.5 + size / 2, data.size - 1) * np.std(data, ddof=1) / math.sqrt(data.size))
    return float(data.mean()) - half, float(data.mean()) + half


def interval(scores: np.ndarray, reps: int | None = None, seed: int = 0, size: float = LEVEL) -> dict[str, Any]:
    """Mean and IQM over units with bootstrap CIs, and the mean's t-interval.

    :param scores: ``(units,)`` per-unit scores (:func:`units`), or a ``(seeds, episodes)`` matrix, which is
        averaged over episodes within each seed first.
    :return: ``n``, ``values`` (the per-unit scores), ``std`` (ddof 1; 0 for one unit), ``mean``,
        ``mean_low``, ``mean_high`` (bootstrap), ``t_low``, ``t_high`` (t-interval), ``iqm``, ``iqm_low``,
        ``iqm_high`` (bootstrap).
    """
    data = _as_units(scores)

    def both(x: np.ndarray) -> np.ndarray:
        return np.array([iqm(x), float(np.mean(x))])

    points, cis = _estimates({"x": data[:, None]}, both, reps, seed, size)
    point, ci = points["x"], cis["x"]
    t_low, t_high = t_interval(data, size)
    return {
        "n": int(data.size),
        "values": data.tolist(),
        "std": float(np.std(data, ddof=1)) if data.size > 1 else 0.0,
        "mean": float(point[1]),
        "mean_low": float(ci[0, 1]),
        "mean_high": float(ci[1, 1]),
        "t_low": t_low,
        "t_high": t_high,
        "iqm": float(point[0]),
        "iqm_low": float(ci[0, 0]),
        "iqm_high": float(ci[1, 0]),
    }


def relative_gain(a: np.ndarray, b: np.ndarray) -> float:
    """``mean(a) / mean(b) - 1`` relative to ``|mean(b)|`` (so a gain stays positive for negative rewards)."""
    return float((np.mean(a) - np.mean(b)) / abs(np.mean(b)))


def absolute_difference(a: np.ndarray, b: np.ndarray) -> float:
    """``mean(a) - mean(b)``."""
    return float(np.mean(a) - np.mean(b))


def welch(a: np.ndarray, b: np.ndarray, size: float = LEVEL) -> dict[str, float]:
    """Welch's t-test of ``mean(a) - mean(b)``: ``value``, ``low``, ``high``, ``p`` (two-sided), ``df``.

    NaN where either side has fewer than 2 units; where both sides have no spread, the interval is the
    point and ``p`` is 0 for a nonzero difference (1 for none).
    """
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    value = float(x.mean() - y.mean())
    if x.size < 2 or y.size < 2:
        return {"value": value, "low": math.nan, "high": math.nan, "p": math.nan, "df": math.nan}
    va, vb = np.var(x, ddof=1) / x.size, np.var(y, ddof=1) / y.size
    if va + vb == 0.0:
        return {"value": value, "low": value, "high": value, "p": float(value == 0.0), "df": math.inf}
    df = float((va + vb) ** 2 / (va**2 / (x.size - 1) + vb**2 / (y.size - 1)))
    half = float(scipy.stats.t.ppf(0.5 + size / 2, df) * math.sqrt(va + vb))
    p = float(2 * scipy.stats.t.sf(abs(value) / math.sqrt(va + vb), df))
    return {"value": value, "low": value - half, "high": value + half, "p": p, "df": df}


def gain_t_interval(a: np.ndarray, b: np.ndarray, size: float = LEVEL) -> tuple[float, float]:
    """Delta-method t-interval of :func:`relative_gain`: ``g = (m_a - m_b) / |m_b|`` has variance about
    ``s_a^2 / (n_a m_b^2) + m_a^2 s_b^2 / (n_b m_b^4)``, with Welch-Satterthwaite degrees of freedom.
    NaN where either side has fewer than 2 units."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size < 2 or y.size < 2:
        return math.nan, math.nan
    ma, mb = x.mean(), y.mean()
    ca = np.var(x, ddof=1) / x.size / mb**2
    cb = ma**2 * np.var(y, ddof=1) / y.size / mb**4
    gain = relative_gain(x, y)
    if ca + cb == 0.0:
        return gain, gain
    df = (ca + cb) ** 2 / (ca**2 / (x.size - 1) + cb**2 / (y.size - 1))
    half = float(scipy.stats.t.ppf(0.5 + size / 2, df) * math.sqrt(ca + cb))
    return gain - half, gain + half


def difference_interval(
    a: np.ndarray,
    b: np.ndarray,
    statistic: Callable[[np.ndarray, np.ndarray], float] = relative_gain,
    reps: int | None = None,
    seed: int = 0,
    size: float = LEVEL,
) -> dict[str, float]:
    """A statistic of two configurations (default :func:`relative_gain`) over their units, with a bootstrap
    CI (each side's units resampled independently), a t-interval beside it, and Welch's p-value of the
    difference of means (the test of "no effect" for either statistic).

    :param a: ``(n_a,)`` per-unit scores (or a ``(seeds, episodes)`` matrix, averaged within seeds).
    :param b: ``(n_b,)`` per-unit scores of the other configuration.
    :param statistic: :func:`relative_gain` or :func:`absolute_difference` (their t-intervals are known);
        any other statistic gets the bootstrap alone (``t_low``, ``t_high`` NaN).
    :return: ``value``, ``low``, ``high`` (bootstrap), ``t_low``, ``t_high``, ``p``, ``n_a``, ``n_b``.
    """
    x, y = _as_units(a), _as_units(b)

    def func(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.array([statistic(p, q)])

    points, cis = _estimates({"d": [x[:, None], y[:, None]]}, func, reps, seed, size)
    test = welch(x, y, size)
    if statistic is absolute_difference:
        t_low, t_high = test["low"], test["high"]
    elif statistic is relative_gain:
        t_low, t_high = gain_t_interval(x, y, size)
    else:
        t_low = t_high = math.nan
    return {
        "value": float(points["d"][0]),
        "low": float(cis["d"][0, 0]),
        "high": float(cis["d"][1, 0]),
        "t_low": float(t_low),
        "t_high": float(t_high),
        "p": test["p"],
        "n_a": int(x.size),
        "n_b": int(y.size),
    }


def curve_band(
    curves: np.ndarray, reps: int | None = None, seed: int = 0, size: float = LEVEL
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
    """rliable score distributions over units: per configuration, the fraction of its units (seeds) scoring
    above each threshold, with bootstrap CIs over them.

    :param score_dict: label -> ``(units,)`` per-unit scores (:func:`units`).
    :return: ``tau`` (thresholds over the pooled range) and per label ``profile``, ``low``, ``high``.
    """
    columns = {label: np.asarray(values, dtype=float).reshape(-1, 1) for label, values in score_dict.items()}
    pooled = np.concatenate([np.ravel(v) for v in columns.values()])
    taus = np.linspace(float(pooled.min()), float(pooled.max()), n_taus)
    with _seeded(seed):
        profiles, cis = _rly().create_performance_profile(columns, taus, reps=REPS if reps is None else reps)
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
    """Per configuration: algorithm, swept value, seeds, budget, and :func:`interval` of each of
    :data:`METRICS` over seeds.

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
            "unit": "seed",
            "train_seconds": [float(r.get("train_seconds", 0.0)) for r in items],
            "commits": sorted({str(r.get("commit", "unknown")) for r in items}),
        }
        for metric in METRICS:
            scores = units(items, metric)
            if scores.size:
                entry[metric] = interval(scores, reps=reps)
        summary[label] = entry
    return summary
