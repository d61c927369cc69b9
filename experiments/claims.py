"""The claims of the paper's Sec. VI-C, checked against result files.

Each claim becomes one :class:`ClaimRow`: the paper's statement, the scenario, the measured value with its
95 % CI (:mod:`experiments.stats`: stratified bootstrap over seeds), the budget it was measured at, and a
verdict:

- ``reproduced``: the measured effect agrees with the claim: for an ordering, every step of it holds with
  a CI that excludes zero; for a percentage, the claimed value lies inside the CI;
- ``contradicted``: the data show the opposite with a CI that excludes zero (an ordering step reversed,
  a claimed gain whose CI lies below zero);
- ``not reproduced at this budget``: neither (CIs that include zero, or a gain of the right sign whose CI
  misses the claimed value): more seeds or slots could still go either way;
- ``not run``: no result files for it.

Rewards are the final deterministic evaluation's team episode rewards (eq. 21); rates and energies the
evaluation's per-episode means. "Speed" is the area under the training curve: the mean training-episode
reward over the whole run, per seed (a learner that gets good sooner has a larger one).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from experiments import stats
from experiments.algorithms import LABELS, LEARNERS, PAPER_ALGOS
from experiments.sweep_specs import ABLATION, CONVERGENCE_EXPERIMENTS, EXPERIMENTS
from experiments.trial import recorded_scenario, resolved_scenario

REPRODUCED, NOT_AT_BUDGET, CONTRADICTED, NOT_RUN = (
    "reproduced",
    "not reproduced at this budget",
    "contradicted",
    "not run",
)
PAPER_BUDGET = 300_000
#: The paper's 60 -> 100 element sum-rate gains (Sec. VI-C, Fig. 5).
RIS_GAINS = {"hmcd": 0.393, "masac": 0.375, "maddpg": 0.347, "sal": 0.300, "random": 0.667}
#: Scenario fields that experiments sweep (left out of an experiment's scenario label).
SWEPT_FIELDS = frozenset({"n_uavs", "ris_rows", "ris_cols"})


@dataclass(frozen=True)
class ClaimRow:
    """One line of the claims table."""

    claim: str
    scenario: str
    measured: str
    budget: str
    verdict: str


@dataclass
class Config:
    """The result files of one configuration (label) of an experiment."""

    label: str
    algo: str
    value: float | None
    results: list[Mapping[str, Any]]
    _intervals: dict[str, dict[str, float]] = field(default_factory=dict, repr=False)

    def scores(self, metric: str) -> np.ndarray:
        """``(seeds, evaluation episodes)`` of an evaluation metric."""
        return stats.score_matrix(self.results, metric)

    def interval(self, metric: str) -> dict[str, float]:
        """:func:`experiments.stats.interval` of :meth:`scores` (computed once)."""
        if metric not in self._intervals:
            self._intervals[metric] = stats.interval(self.scores(metric))
        return self._intervals[metric]

    def speed(self) -> np.ndarray:
        """Per seed, the mean training-episode reward over the run (area under the training curve)."""
        return np.array(
            [np.mean([row["episode_reward"] for row in r["history"]]) if r["history"] else np.nan for r in self.results]
        )

    @property
    def budget(self) -> str:
        slots = int(self.results[0]["spec"]["timesteps"])
        episodes = len(self.results[0]["episodes"])
        trained = f"x {slots:,} slots" if slots else "untrained"
        return f"{len(self.results)} seeds{' ' if slots else ', '}{trained}, {episodes} eval. episodes"


def configurations(experiment: str, results: Sequence[Mapping[str, Any]]) -> list[Config]:
    """The configurations found in an experiment's result files (swept value read back from the spec), in
    the registry's order: by algorithm (the paper's order, then the ablation variants), then by value."""
    registry = EXPERIMENTS[experiment]
    configs = [
        Config(label, str(items[0]["spec"]["algo"]), registry.value_of(items[0]["spec"]), list(items))
        for label, items in stats.group_results(results).items()
    ]
    order = [*PAPER_ALGOS, *ABLATION]

    def key(c: Config) -> tuple[int, float, str]:
        name = c.label if c.label in ABLATION else c.algo
        return (order.index(name) if name in order else len(order), c.value or 0.0, c.label)

    return sorted(configs, key=key)


def _by_algo(configs: Sequence[Config]) -> dict[str, Config]:
    """The configurations labelled by their algorithm alone (no override), by algorithm."""
    return {c.algo: c for c in configs if c.label == c.algo}


def _budget(configs: Sequence[Config]) -> str:
    trained = [c for c in configs if c.algo != "random" and int(c.results[0]["spec"]["timesteps"]) > 0]
    budget = (trained or list(configs))[0].budget
    return f"{budget} (paper: {PAPER_BUDGET:,} slots)" if trained else budget


def _ci(value: Mapping[str, float], percent: bool = False) -> str:
    if percent:
        return f"{100 * value['value']:+.1f}% [{100 * value['low']:+.1f}, {100 * value['high']:+.1f}]"
    return f"{value['value']:.2f} [{value['low']:.2f}, {value['high']:.2f}]"


def _iqm(config: Config, metric: str) -> str:
    value = config.interval(metric)
    return f"{value['iqm']:.2f} [{value['iqm_low']:.2f}, {value['iqm_high']:.2f}]"


def _absolute(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(a) - np.mean(b))


def ordering(
    items: Sequence[tuple[str, np.ndarray]], higher_is_better: bool = True
) -> tuple[str, str, list[dict[str, float]]]:
    """Verdict of "items[0] > items[1] > ...": each adjacent step's mean difference with its CI."""
    steps = []
    for (_, a), (_, b) in itertools.pairwise(items):
        steps.append(
            stats.difference_interval(a, b, _absolute)
            if higher_is_better
            else stats.difference_interval(b, a, _absolute)
        )
    if all(step["low"] > 0 for step in steps):
        verdict = REPRODUCED
    elif any(step["high"] < 0 for step in steps):
        verdict = CONTRADICTED
    else:
        verdict = NOT_AT_BUDGET
    measured = sorted(items, key=lambda item: -float(np.mean(item[1])) if higher_is_better else float(np.mean(item[1])))
    order = (" > " if higher_is_better else " < ").join(name for name, _ in measured)
    return verdict, order, steps


def gain_verdict(gain: Mapping[str, float], claimed: float) -> str:
    """Verdict of a claimed relative gain against its measured CI."""
    if gain["low"] - 1e-9 <= claimed <= gain["high"] + 1e-9:  # float rounding of exact data
        return REPRODUCED
    if gain["high"] < 0 < claimed or gain["low"] > 0 > claimed:
        return CONTRADICTED
    return NOT_AT_BUDGET


def convergence_claims(configs: Sequence[Config], scenario: str = "default") -> list[ClaimRow]:
    """Ranking, speed, and the reward gains over MASAC and MADDPG (Fig. 2(c)) on one scenario."""
    algos = _by_algo(configs)
    rows = []
    claim = "Convergence ranking (final reward): HMCD > MASAC > MADDPG > SAL > Random"
    present = [algo for algo in PAPER_ALGOS if algo in algos]
    if len(present) >= 2:
        verdict, order, steps = ordering([(LABELS[a], algos[a].scores("episode_reward")) for a in present])
        iqms = ", ".join(f"{LABELS[a]} {_iqm(algos[a], 'episode_reward')}" for a in present)
        detail = "; ".join(f"{LABELS[a]}-{LABELS[b]} {_ci(s)}" for a, b, s in zip(present, present[1:], steps))
        missing = [a for a in PAPER_ALGOS if a not in algos]  # the whole ranking needs every algorithm
        if missing:
            detail += f"; not run: {', '.join(LABELS[a] for a in missing)}"
            verdict = NOT_AT_BUDGET if verdict == REPRODUCED else verdict
        rows.append(
            ClaimRow(
                claim,
                scenario,
                f"measured order {order}; IQM {iqms}; differences of means {detail}",
                _budget([algos[a] for a in present]),
                verdict,
            )
        )
    else:
        rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    claim = "HMCD converges fastest (area under the training curve)"
    learners = [a for a in LEARNERS if a in algos and algos[a].results[0]["history"]]
    if "hmcd" in learners and len(learners) >= 2:
        others = sorted((a for a in learners if a != "hmcd"), key=lambda a: -float(np.nanmean(algos[a].speed())))
        verdict, _, steps = ordering([("HMCD", algos["hmcd"].speed()), (LABELS[others[0]], algos[others[0]].speed())])
        values = ", ".join(f"{LABELS[a]} {np.nanmean(algos[a].speed()):.2f}" for a in learners)
        rows.append(
            ClaimRow(
                claim,
                scenario,
                f"mean training reward {values}; HMCD - {LABELS[others[0]]} (best other) {_ci(steps[0])}",
                _budget([algos[a] for a in learners]),
                verdict,
            )
        )
    else:
        rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    for other, claimed in (("masac", 1.25), ("maddpg", 2.00)):
        claim = f"HMCD reward {claimed:+.0%} vs {LABELS[other]}"
        if "hmcd" in algos and other in algos:
            gain = stats.difference_interval(
                algos["hmcd"].scores("episode_reward"), algos[other].scores("episode_reward")
            )
            rows.append(
                ClaimRow(
                    claim,
                    scenario,
                    f"{_ci(gain, percent=True)} (final evaluation reward, relative to |{LABELS[other]}|)",
                    _budget([algos["hmcd"], algos[other]]),
                    gain_verdict(gain, claimed),
                )
            )
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    return rows


def _swept(configs: Sequence[Config]) -> tuple[list[float], dict[str, dict[float, Config]]]:
    values = sorted({c.value for c in configs if c.value is not None})
    table: dict[str, dict[float, Config]] = {}
    for c in configs:
        if c.value is not None:
            table.setdefault(c.algo, {})[c.value] = c
    return values, table


def uav_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """Rate and energy grow with N_M for every algorithm; HMCD best (highest rate, lowest energy) at each N_M."""
    values, table = _swept(configs)
    rows = []
    for metric, noun in (("rate_mbps", "Sum rate"), ("energy_kj", "Total UAV energy")):
        claim = f"{noun} grows with N_M (every algorithm)"
        ends = [a for a in PAPER_ALGOS if a in table and values and {values[0], values[-1]} <= table[a].keys()]
        if len(values) >= 2 and ends:
            gains = {
                a: stats.difference_interval(table[a][values[-1]].scores(metric), table[a][values[0]].scores(metric))
                for a in ends
            }
            missing = [a for a in PAPER_ALGOS if a not in ends]  # "every algorithm" needs all of them
            verdict = (
                CONTRADICTED
                if any(g["high"] < 0 for g in gains.values())
                else REPRODUCED
                if all(g["low"] > 0 for g in gains.values()) and not missing
                else NOT_AT_BUDGET
            )
            text = "; ".join(f"{LABELS[a]} {_ci(g, percent=True)}" for a, g in gains.items())
            if missing:
                text += f"; not run: {', '.join(LABELS[a] for a in missing)}"
            rows.append(
                ClaimRow(
                    claim,
                    scenario,
                    f"N_M {values[0]:g} -> {values[-1]:g}: {text}",
                    _budget([table[a][values[0]] for a in ends]),
                    verdict,
                )
            )
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    for metric, noun, higher in (("rate_mbps", "highest sum rate", True), ("energy_kj", "lowest energy", False)):
        claim = f"HMCD has the {noun} at every N_M"
        verdicts, texts = [], []
        for value in values:
            present = [a for a in PAPER_ALGOS if value in table.get(a, {})]
            if "hmcd" not in present or len(present) < 2:
                continue
            means = {a: float(np.mean(table[a][value].scores(metric))) for a in present if a != "hmcd"}
            rival = max(means, key=means.get) if higher else min(means, key=means.get)  # type: ignore[arg-type]
            verdict, _, steps = ordering(
                [("HMCD", table["hmcd"][value].scores(metric)), (LABELS[rival], table[rival][value].scores(metric))],
                higher,
            )
            verdicts.append(verdict)
            texts.append(
                f"N_M {value:g}: {f'HMCD - {LABELS[rival]}' if higher else f'{LABELS[rival]} - HMCD'} {_ci(steps[0])}"
            )
        if verdicts:
            verdict = (
                REPRODUCED
                if all(v == REPRODUCED for v in verdicts)
                else CONTRADICTED
                if CONTRADICTED in verdicts
                else NOT_AT_BUDGET
            )
            rows.append(ClaimRow(claim, scenario, "; ".join(texts), _budget(list(table["hmcd"].values())), verdict))
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    return rows


def ris_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """The 60 -> 100 element sum-rate gain of each algorithm (the smallest -> largest N_S present)."""
    values, table = _swept(configs)
    rows = []
    for algo, claimed in RIS_GAINS.items():
        claim = f"{LABELS[algo]} sum rate {claimed:+.1%} from 60 to 100 STAR-RIS elements"
        runs = table.get(algo, {})
        if len(values) >= 2 and {values[0], values[-1]} <= runs.keys():
            gain = stats.difference_interval(runs[values[-1]].scores("rate_mbps"), runs[values[0]].scores("rate_mbps"))
            rows.append(
                ClaimRow(
                    claim,
                    scenario,
                    f"N_S {values[0]:g} -> {values[-1]:g}: {_ci(gain, percent=True)}",
                    _budget([runs[values[0]]]),
                    gain_verdict(gain, claimed),
                )
            )
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", NOT_RUN))
    return rows


def scenario_value(value: Any) -> str:
    """A scenario field's value as a ``--env key=value`` flag spells it (``10``, ``(1500,1449,61)``)."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "(" + ",".join(scenario_value(v) for v in value) + ")"
    return str(value)


def scenario_differences(scenario: Mapping[str, Any], reference: Mapping[str, Any]) -> list[str]:
    """``key=value`` for each field (swept ones aside) where a resolved scenario differs from a reference."""
    return [
        f"{key}={scenario_value(value)}"
        for key, value in scenario.items()
        if key not in SWEPT_FIELDS and value != reference.get(key)
    ]


def scenario_label(name: str, configs: Sequence[Config]) -> str:
    """How an experiment's scenario differs from today's defaults (``field=value, ...``, or ``default``).

    Read from its result files (:func:`experiments.trial.recorded_scenario`), so that files made before a
    default changed say so; with no files, from the experiment's fixed overrides. Files of different
    scenarios in one experiment are listed apart, joined by `` | ``.
    """
    defaults = resolved_scenario({})
    results = [result for config in configs for result in config.results]
    scenarios = [recorded_scenario(r) for r in results] or [resolved_scenario(EXPERIMENTS[name].env_kwargs)]
    labels = {", ".join(scenario_differences(scenario, defaults)) or "default" for scenario in scenarios}
    return " | ".join(sorted(labels))


def all_claims(configs_of: Mapping[str, Sequence[Config]]) -> list[ClaimRow]:
    """Every claim, from the configurations of each experiment (:func:`configurations`, by experiment name)."""
    checks = (
        (convergence_claims, CONVERGENCE_EXPERIMENTS),
        (uav_claims, ("uav_count", "uav_count_blocked")),
        (ris_claims, ("ris_size", "ris_size_blocked")),
    )
    rows = []
    for check, names in checks:
        for name in names:
            configs = configs_of.get(name, [])
            rows += check(configs, scenario_label(name, configs))
    return rows
