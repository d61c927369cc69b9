"""The claims of the paper's Sec. VI-C, checked against result files.

Each claim becomes one :class:`ClaimRow`: the paper's statement, the scenario, the measured effect with its
95 % CIs over training seeds (:mod:`experiments.stats`: the bootstrap, then the t-interval, and Welch's
p-value), the budget it was measured at, the convergence gate of every trained configuration it rests on,
and a verdict by the rules of :mod:`experiments.verdicts` (``reproduced``, ``contradicted``,
``inconclusive``, ``not converged at this budget``, ``too few seeds``, ``not run``).

Rewards are the final deterministic evaluation's team episode rewards (eq. 21); rates and energies the
evaluation's per-episode means; each averaged over the evaluation episodes within a seed. "Speed" is the
area under the training curve: the mean training-episode reward over the whole run, per seed (a learner
that gets good sooner has a larger one).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from experiments import stats, verdicts
from experiments.algorithms import LABELS, LEARNERS, PAPER_ALGOS
from experiments.evaluation import EVAL_SEED_BASE
from experiments.sweep_specs import ABLATION, CONVERGENCE_EXPERIMENTS, EXPERIMENTS
from experiments.trial import recorded_scenario, resolved_scenario
from experiments.verdicts import NOT_RUN

PAPER_BUDGET_EPISODES = 3000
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
    gate: str
    verdict: str


@dataclass
class Config:
    """The result files of one configuration (label) of an experiment."""

    label: str
    algo: str
    value: float | None
    results: list[Mapping[str, Any]]
    _intervals: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)

    @property
    def trained(self) -> bool:
        return self.algo in LEARNERS and int(self.results[0]["spec"]["timesteps"]) > 0

    def matrix(self, metric: str) -> np.ndarray:
        """``(seeds, evaluation episodes)`` of an evaluation metric."""
        return stats.score_matrix(self.results, metric)

    def scores(self, metric: str) -> np.ndarray:
        """``(seeds,)``: each seed's mean of an evaluation metric over its evaluation episodes."""
        return stats.units(self.results, metric)

    def interval(self, metric: str) -> dict[str, Any]:
        """:func:`experiments.stats.interval` over seeds of :meth:`scores` (computed once)."""
        if metric not in self._intervals:
            self._intervals[metric] = stats.interval(self.scores(metric))
        return self._intervals[metric]

    def speed(self) -> np.ndarray:
        """Per seed with a training history, the mean training-episode reward over the run."""
        histories = [r["history"] for r in self.results if r["history"]]
        return np.array([np.mean([row["episode_reward"] for row in history]) for history in histories])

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


HELD_OUT, TUNING = "held-out", "tuning"


def evaluation_sets(results: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """An experiment's result files by evaluation set: ``held-out`` (evaluated on env seeds other than the
    tuning episodes', ``spec.eval_seed_start`` != 100000) and ``tuning`` (the rest), the held-out set first;
    only the sets that have files."""
    sets: dict[str, list[Mapping[str, Any]]] = {HELD_OUT: [], TUNING: []}
    for result in results:
        start = int(result["spec"]["eval_seed_start"])
        sets[TUNING if start == EVAL_SEED_BASE else HELD_OUT].append(result)
    return {name: items for name, items in sets.items() if items}


def gates(configs: Sequence[Config], chosen: Sequence[Config]) -> list[verdicts.Gate]:
    """The gate of each configuration in ``chosen`` that has seeds to count: a learner's convergence gate
    against the scripted references of ``configs`` at the same swept value (a reference without one, as in a
    sweep of a learner's hyperparameter, counts at every value), Random's seed count."""
    found = []
    for config in chosen:
        if config.trained:
            references = {
                c.algo: float(np.mean(c.scores("episode_reward")))
                for c in configs
                if c.algo in verdicts.REFERENCES and c.value in (config.value, None)
            }
            found.append(verdicts.convergence_gate(config.label, config.results, references))
        elif config.algo not in verdicts.REFERENCES:
            found.append(verdicts.Gate(config.label, len(config.results), trained=False))
    return found


def _by_algo(configs: Sequence[Config]) -> dict[str, Config]:
    """The configurations labelled by their algorithm alone (no override), by algorithm."""
    return {c.algo: c for c in configs if c.label == c.algo}


def _budget(configs: Sequence[Config]) -> str:
    trained = [c for c in configs if c.trained]
    budget = (trained or list(configs))[0].budget
    return f"{budget} (paper: {PAPER_BUDGET_EPISODES:,} episodes)" if trained else budget


def _ci(value: Mapping[str, float], percent: bool = False) -> str:
    """``+19.0% [+7.8, +30.2], t [-10.4, +48.3], p = 0.08`` (the bootstrap CI, the t-interval, Welch's p)."""
    scale, unit, digits = (100.0, "%", 1) if percent else (1.0, "", 2)

    def num(x: float, signed: bool = True) -> str:
        return "nan" if np.isnan(x) else f"{scale * x:{'+' if signed else ''}.{digits}f}"

    text = f"{num(value['value'], percent)}{unit} [{num(value['low'], percent)}, {num(value['high'], percent)}]"
    if "t_low" in value and not np.isnan(value["t_low"]):
        text += f", t [{num(value['t_low'], percent)}, {num(value['t_high'], percent)}]"
    if "p" in value and not np.isnan(value["p"]):
        text += f", p = {value['p']:.2g}"
    return text


def _mean(config: Config, metric: str) -> str:
    value = config.interval(metric)
    return f"{value['mean']:.1f} (n={value['n']})"


def _judged(effects: Sequence[str], gated: Sequence[verdicts.Gate]) -> str:
    """The claim's verdict: the gate's when a trained configuration fails it, else the effects' combined."""
    return verdicts.gate_verdict(gated) or verdicts.combine(effects)


def _gate_text(gated: Sequence[verdicts.Gate]) -> str:
    return verdicts.summary(gated)


def ordering(
    items: Sequence[tuple[str, np.ndarray]], higher_is_better: bool = True
) -> tuple[str, str, list[dict[str, float]]]:
    """Effect verdict of "items[0] > items[1] > ..." (per-seed scores): each adjacent step's difference of
    means with its CIs, every step judged by :func:`experiments.verdicts.effect_verdict`."""
    steps = [
        stats.difference_interval(a, b, stats.absolute_difference)
        if higher_is_better
        else stats.difference_interval(b, a, stats.absolute_difference)
        for (_, a), (_, b) in itertools.pairwise(items)
    ]
    verdict = verdicts.combine([verdicts.effect_verdict(step) for step in steps])
    measured = sorted(items, key=lambda item: -float(np.mean(item[1])) if higher_is_better else float(np.mean(item[1])))
    order = (" > " if higher_is_better else " < ").join(name for name, _ in measured)
    return verdict, order, steps


def gain_verdict(gain: Mapping[str, float], claimed: float) -> str:
    """Effect verdict of a claimed relative gain against its measured CIs."""
    return verdicts.effect_verdict(gain, direction=1 if claimed >= 0 else -1, size=claimed)


def _ranking(configs: Sequence[Config], algos: Mapping[str, Config], scenario: str) -> ClaimRow:
    claim = "Convergence ranking (final reward): HMCD > MASAC > MADDPG > SAL > Random"
    present = [algo for algo in PAPER_ALGOS if algo in algos]
    if len(present) < 2:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    effect, order, steps = ordering([(LABELS[a], algos[a].scores("episode_reward")) for a in present])
    means = ", ".join(f"{LABELS[a]} {_mean(algos[a], 'episode_reward')}" for a in present)
    detail = "; ".join(f"{LABELS[a]}-{LABELS[b]} {_ci(s)}" for a, b, s in zip(present, present[1:], steps))
    missing = [a for a in PAPER_ALGOS if a not in algos]  # the whole ranking needs every algorithm
    if missing:
        detail += f"; not run: {', '.join(LABELS[a] for a in missing)}"
        effect = verdicts.INCONCLUSIVE if effect == verdicts.REPRODUCED else effect
    gated = gates(configs, [algos[a] for a in present])
    return ClaimRow(
        claim,
        scenario,
        f"measured order {order}; means {means}; differences of means {detail}",
        _budget([algos[a] for a in present]),
        _gate_text(gated),
        _judged([effect], gated),
    )


def _speed(configs: Sequence[Config], algos: Mapping[str, Config], scenario: str) -> ClaimRow:
    claim = "HMCD converges fastest (area under the training curve)"
    learners = [a for a in LEARNERS if a in algos and algos[a].speed().size]
    if "hmcd" not in learners or len(learners) < 2:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    others = sorted((a for a in learners if a != "hmcd"), key=lambda a: -float(np.mean(algos[a].speed())))
    effect, _, steps = ordering([("HMCD", algos["hmcd"].speed()), (LABELS[others[0]], algos[others[0]].speed())])
    values = ", ".join(f"{LABELS[a]} {np.mean(algos[a].speed()):.2f}" for a in learners)
    gated = gates(configs, [algos[a] for a in learners])
    return ClaimRow(
        claim,
        scenario,
        f"mean training reward {values}; HMCD - {LABELS[others[0]]} (best other) {_ci(steps[0])}",
        _budget([algos[a] for a in learners]),
        _gate_text(gated),
        _judged([effect], gated),
    )


def convergence_claims(configs: Sequence[Config], scenario: str = "default") -> list[ClaimRow]:
    """Ranking, speed, and the reward gains over MASAC and MADDPG (Fig. 2(c)) on one scenario."""
    algos = _by_algo(configs)
    rows = [_ranking(configs, algos, scenario), _speed(configs, algos, scenario)]
    for other, claimed in (("masac", 1.25), ("maddpg", 2.00)):
        claim = f"HMCD reward {claimed:+.0%} vs {LABELS[other]}"
        if "hmcd" in algos and other in algos:
            gain = stats.difference_interval(
                algos["hmcd"].scores("episode_reward"), algos[other].scores("episode_reward")
            )
            gated = gates(configs, [algos["hmcd"], algos[other]])
            rows.append(
                ClaimRow(
                    claim,
                    scenario,
                    f"{_ci(gain, percent=True)} (final evaluation reward, relative to |{LABELS[other]}|)",
                    _budget([algos["hmcd"], algos[other]]),
                    _gate_text(gated),
                    _judged([gain_verdict(gain, claimed)], gated),
                )
            )
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN))
    return rows


def _swept(configs: Sequence[Config]) -> tuple[list[float], dict[str, dict[float, Config]]]:
    values = sorted({c.value for c in configs if c.value is not None})
    table: dict[str, dict[float, Config]] = {}
    for c in configs:
        if c.value is not None:
            table.setdefault(c.algo, {})[c.value] = c
    return values, table


def _growth(
    configs: Sequence[Config],
    claim: str,
    scenario: str,
    metric: str,
    policies: Sequence[str],
    unit: str,
    every: bool = True,
) -> ClaimRow:
    """The claim that ``metric`` grows from the smallest to the largest swept value, for each of ``policies``
    (``every``: each must have been run, as "every algorithm" says; else those that were)."""
    values, table = _swept(configs)
    ends = [a for a in policies if a in table and values and {values[0], values[-1]} <= table[a].keys()]
    if len(values) < 2 or not ends:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    scores: Callable[[Config], np.ndarray] = (
        (lambda c: c.scores(metric)) if unit == "seed" else (lambda c: stats.units(c.results, metric, "episode"))
    )
    gains = {a: stats.difference_interval(scores(table[a][values[-1]]), scores(table[a][values[0]])) for a in ends}
    effects = [verdicts.effect_verdict(g) for g in gains.values()]
    text = "; ".join(f"{LABELS[a]} {_ci(g, percent=True)}" for a, g in gains.items())
    missing = [a for a in policies if a not in ends]  # "every algorithm" needs all of them
    if missing and every:
        text += f"; not run: {', '.join(LABELS[a] for a in missing)}"
        effects.append(verdicts.INCONCLUSIVE)
    gated = gates(configs, [table[a][v] for a in ends for v in (values[0], values[-1])])
    unit_text = "" if unit == "seed" else " (per evaluation episode)"
    return ClaimRow(
        claim,
        scenario,
        f"N_M {values[0]:g} -> {values[-1]:g}{unit_text}: {text}",
        _budget([table[a][values[0]] for a in ends]),
        _gate_text(gated) if gated else "scripted references (deterministic): no gate",
        _judged(effects, gated),
    )


def _best_at_every_value(configs: Sequence[Config], claim: str, scenario: str, metric: str, higher: bool) -> ClaimRow:
    values, table = _swept(configs)
    effects, texts, chosen = [], [], []
    for value in values:
        present = [a for a in PAPER_ALGOS if value in table.get(a, {})]
        if "hmcd" not in present or len(present) < 2:
            continue
        means = {a: float(np.mean(table[a][value].scores(metric))) for a in present if a != "hmcd"}
        rival = max(means, key=means.__getitem__) if higher else min(means, key=means.__getitem__)
        effect, _, steps = ordering(
            [("HMCD", table["hmcd"][value].scores(metric)), (LABELS[rival], table[rival][value].scores(metric))],
            higher,
        )
        effects.append(effect)
        chosen += [table[a][value] for a in present]
        step = f"HMCD - {LABELS[rival]}" if higher else f"{LABELS[rival]} - HMCD"
        texts.append(f"N_M {value:g}: {step} {_ci(steps[0])}")
    if not effects:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    gated = gates(configs, chosen)
    return ClaimRow(
        claim,
        scenario,
        "; ".join(texts),
        _budget(list(table["hmcd"].values())),
        _gate_text(gated),
        _judged(effects, gated),
    )


def uav_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """Rate grows with N_M for every algorithm; energy grows with N_M (judged from the scripted references,
    as it holds for any policy); HMCD best (highest rate, lowest energy) at each N_M."""
    return [
        _growth(configs, "Sum rate grows with N_M (every algorithm)", scenario, "rate_mbps", PAPER_ALGOS, "seed"),
        _growth(
            configs,
            "Total UAV energy grows with N_M (any policy: judged from the scripted references)",
            scenario,
            "energy_kj",
            verdicts.REFERENCES,
            "episode",
            every=False,
        ),
        _best_at_every_value(configs, "HMCD has the highest sum rate at every N_M", scenario, "rate_mbps", True),
        _best_at_every_value(configs, "HMCD has the lowest energy at every N_M", scenario, "energy_kj", False),
    ]


def ris_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """The 60 -> 100 element sum-rate gain of each algorithm (the smallest -> largest N_S present)."""
    values, table = _swept(configs)
    rows = []
    for algo, claimed in RIS_GAINS.items():
        claim = f"{LABELS[algo]} sum rate {claimed:+.1%} from 60 to 100 STAR-RIS elements"
        runs = table.get(algo, {})
        if len(values) >= 2 and {values[0], values[-1]} <= runs.keys():
            gain = stats.difference_interval(runs[values[-1]].scores("rate_mbps"), runs[values[0]].scores("rate_mbps"))
            gated = gates(configs, [runs[values[0]], runs[values[-1]]])
            rows.append(
                ClaimRow(
                    claim,
                    scenario,
                    f"N_S {values[0]:g} -> {values[-1]:g}: {_ci(gain, percent=True)}",
                    _budget([runs[values[0]]]),
                    _gate_text(gated),
                    _judged([gain_verdict(gain, claimed)], gated),
                )
            )
        else:
            rows.append(ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN))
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
    default changed say so; with no files, from the experiment's fixed overrides. The fields a variant sets
    itself (``ris_controller`` of the ablation's ``hmcd_ris_fixed``) are its configuration, not the scenario,
    and are left out like the swept fields. Files of different scenarios in one experiment are listed apart,
    joined by ``"; "`` (the label stands in a table cell).
    """
    defaults = resolved_scenario({})
    variants = EXPERIMENTS[name].variants
    results = [result for config in configs for result in config.results]
    labels = set()
    for result in results:
        own = variants[result["label"]][1] if result.get("label") in variants else {}
        differences = scenario_differences(recorded_scenario(result), defaults)
        labels.add(", ".join(d for d in differences if d.split("=", 1)[0] not in own) or "default")
    if not results:
        labels.add(
            ", ".join(scenario_differences(resolved_scenario(EXPERIMENTS[name].scenario), defaults)) or "default"
        )
    return "; ".join(sorted(labels))


def all_claims(configs_of: Mapping[str, Sequence[Config]], sets_of: Mapping[str, str] | None = None) -> list[ClaimRow]:
    """Every claim, from the configurations of each experiment (:func:`configurations`, by experiment name).

    :param sets_of: experiment name -> the evaluation set its configurations come from (:func:`evaluation_sets`),
        named in each row's budget.
    """
    from experiments import claims_training  # it builds on this module's rows and helpers

    checks = (
        (convergence_claims, CONVERGENCE_EXPERIMENTS),
        (claims_training.lr_claims, ("lr",)),
        (claims_training.gamma_claims, ("gamma",)),
        (uav_claims, ("uav_count", "uav_count_blocked")),
        (ris_claims, ("ris_size", "ris_size_blocked")),
        (claims_training.ablation_claims, ("ablation",)),
    )
    rows = []
    for check, names in checks:
        for name in names:
            configs = configs_of.get(name, [])
            found = check(configs, scenario_label(name, configs))
            if sets_of and name in sets_of:
                found = [
                    replace(row, budget=f"{row.budget}; {sets_of[name]} seeds") if row.verdict != NOT_RUN else row
                    for row in found
                ]
            rows += found
    return rows
