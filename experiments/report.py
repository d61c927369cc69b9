"""``docs/results.md`` and its figures, rebuilt from the result files alone (no training).

:func:`build_report` (the ``report`` verb, ``python -m experiments report``; ``make report`` writes the
committed ``docs/``) reads every ``<results>/<experiment>/<label>/seed_<s>/result.json`` that
:mod:`experiments.sweep` wrote, for the experiments of :data:`experiments.sweep_specs.EXPERIMENTS`, and
writes:

- ``<docs>/results.md``: the claims of the paper's Sec. VI-C beside the measured values with 95 % CIs,
  budgets and verdicts (:mod:`experiments.claims`), then one table per experiment (per configuration:
  seeds, slots, IQM and mean of the evaluation reward with CIs, sum rate, energy, training time, code
  version), with "not run" where there are no result files;
- ``<docs>/figures/<experiment>.png``: what the experiment's ``kind`` in the registry says, training curves with
  CI bands over seeds (``convergence`` and ``curves``: the convergence experiments, ``lr``, ``gamma``) or
  grouped bars of its ``panels`` with CI error bars (``bars``: ``uav_count*``, ``ris_size*``, ``ablation``,
  ``learning_ab``), and rliable performance profiles of the final evaluation reward
  (``<experiment>_profiles.png``); for the ``convergence`` kind also the top view of each learner's
  recorded evaluation episode (``<experiment>_trajectories.png``) and the swarm's mean distance to the
  STAR-RIS per slot over seeds (``<experiment>_approach.png``, with a table of where the swarms ended and
  how fast they still flew). A ``trajectory`` experiment (Fig. 6) has no section.

:func:`figures` is also how ``python -m experiments figure FIGURE`` draws a figure from the result files it
has just written.

The bootstrap is seeded, so the same result files give the same document.
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from experiments import claims, result_files, stats, verdicts
from experiments.algorithms import UNTRAINED
from experiments.evaluation import EVAL_SEED_BASE
from experiments.plotting import moving_average, plot_convergence, plot_profiles, plot_sweep
from experiments.report_scale import scale_section
from experiments.report_swarms import approach, trajectories
from experiments.sweep_specs import BARS, CONVERGENCE, EXPERIMENTS
from experiments.trial import (
    TrialSpec,
    recorded_hyperparams,
    recorded_scenario,
    resolved_hyperparams,
    resolved_scenario,
)

ROOT = Path(__file__).resolve().parent.parent
#: The heading of each evaluation set's table (docs/statistics.md, "Tuning and reporting seeds").
EVALUATION_SET_TITLES = {
    claims.HELD_OUT: "Held-out seeds (evaluation episodes never used to choose a default)",
    claims.TUNING: "Tuning seeds (evaluation episodes from 100000, on which the defaults were chosen)",
}
#: Episodes of the trailing moving average of the training curves.
WINDOW = 5
#: The experiments with a section in results.md, in the registry's order.
REPORTED = {name: experiment for name, experiment in EXPERIMENTS.items() if experiment.reported}


def load_results(root: Path) -> dict[str, list[dict[str, Any]]]:
    """Experiment name -> its result files (parsed and checked: :mod:`experiments.result_files`), for every
    experiment folder under ``root``.

    :raises SystemExit: listing every damaged, foreign, duplicated or inconsistent file, each with its problem.
    """
    try:
        return result_files.load_experiments(root, EXPERIMENTS)
    except result_files.ResultFileError as error:
        raise SystemExit(f"the report reads only whole, consistent result files; fix or remove:\n{error}") from error


def _curves(configs: Sequence[claims.Config], window: int = WINDOW) -> dict[str, dict[str, Any]]:
    """Training-reward curves per configuration, smoothed over ``window`` episodes, mean and 95 % CI band over
    seeds."""
    curves = {}
    for config in configs:
        histories = [[row["episode_reward"] for row in r["history"]] for r in config.results]
        length = min(len(h) for h in histories)
        if length == 0:
            continue
        smoothed = moving_average(np.array([h[:length] for h in histories], dtype=float), window)
        curves[config.label] = {"x": list(range(1, length + 1)), **stats.curve_band(smoothed, reps=1000)}
    return curves


def _interval_or_nan(config: claims.Config | None, metric: str) -> dict[str, float]:
    if config is None:
        return {"mean": np.nan, "mean_low": np.nan, "mean_high": np.nan}
    return config.interval(metric)


def figures(name: str, configs: Sequence[claims.Config], folder: Path, window: int = WINDOW) -> list[Path]:
    """The figures of one experiment (see the module docstring), as its :attr:`~experiments.sweep_specs.Experiment.kind`
    says: training curves (smoothed over ``window`` episodes) or grouped bars, and performance profiles."""
    experiment = EXPERIMENTS[name]
    title = f"{name} ({experiment.figure})"
    if experiment.kind == BARS:
        paths = [_bars(name, configs, folder, title)]
    else:
        paths = _training_curves(name, configs, folder, title, window)
    scores = {c.label: c.scores("episode_reward") for c in configs if experiment.key is None}
    if len(scores) >= 2:
        profiles = stats.performance_profiles(scores, reps=1000)
        paths.append(plot_profiles(profiles, folder / f"{name}_profiles.png", title=f"{title}: performance profiles"))
    return paths


def _training_curves(
    name: str, configs: Sequence[claims.Config], folder: Path, title: str, window: int = WINDOW
) -> list[Path]:
    """The learners' training curves with the references' evaluation rewards as lines; for a
    :data:`~experiments.sweep_specs.CONVERGENCE` experiment also the swarms' top views."""
    paths = []
    curves = _curves([c for c in configs if c.algo not in UNTRAINED], window)
    baselines = {}
    for config in configs:
        if config.algo in UNTRAINED:
            value = config.interval("episode_reward")
            baselines[f"{config.label} (evaluation)"] = {
                "mean": value["mean"],
                "low": value["mean_low"],
                "high": value["mean_high"],
            }
    if curves:
        paths.append(
            plot_convergence(
                curves,
                folder / f"{name}.png",
                baselines=baselines,
                ylabel=f"training episode reward (mean of {window}; 95% CI over seeds)",
                title=title,
            )
        )
    if EXPERIMENTS[name].kind == CONVERGENCE:
        drawn = trajectories(name, configs, folder)
        paths += [drawn] if drawn is not None else []
    return paths


def _bars(name: str, configs: Sequence[claims.Config], folder: Path, title: str) -> Path:
    """Grouped bars of the experiment's panels: one group per swept value (or one for all the variants)."""
    experiment = EXPERIMENTS[name]
    variants = experiment.key is None
    rows: dict[str, dict[float | None, claims.Config]] = {}
    if variants:
        x: list[float] = [0.0]
        rows = {c.label: {None: c} for c in configs}
    else:
        x = sorted({c.value for c in configs if c.value is not None})
        for c in configs:
            rows.setdefault(c.algo, {})[c.value] = c
    series: dict[str, dict[str, dict[str, list[float]]]] = {}
    for label, by_value in rows.items():
        series[label] = {}
        for metric, _ in experiment.panels:
            values = [_interval_or_nan(by_value.get(None if variants else v), metric) for v in x]
            series[label][metric] = {
                "mean": [v["mean"] for v in values],
                "low": [v["mean_low"] for v in values],
                "high": [v["mean_high"] for v in values],
            }
    return plot_sweep(
        x,
        series,
        folder / f"{name}.png",
        list(experiment.panels),
        experiment.xlabel,
        f"{title}: mean and 95% CI over seeds",
        ticks=["variants"] if variants else None,
    )


def _env_flags(name: str, config: claims.Config) -> str:
    """``--env`` pairs of the fields where a configuration's recorded scenario differs from what the
    experiment's command resolves today (swept fields aside), e.g. files made under an earlier default."""
    experiment = EXPERIMENTS[name]
    variant = experiment.variants[config.label][1] if config.label in experiment.variants else {}
    wanted = resolved_scenario({**experiment.scenario, **variant})
    return " ".join(claims.scenario_differences(recorded_scenario(config.results[0]), wanted))


def _param_flags(name: str, config: claims.Config) -> str:
    """``--param`` pairs of the zoo-config keys where a configuration's recorded learner differs from what the
    experiment's command resolves today, e.g. files made before a zoo config changed."""
    experiment = EXPERIMENTS[name]
    first = config.results[0]
    overrides = experiment.declared_hyperparams(config.label, config.algo, config.value)
    wanted = resolved_hyperparams(TrialSpec(**{**first["spec"], "env_kwargs": {}, "hyperparams": overrides}))
    recorded = recorded_hyperparams(first)
    return " ".join(
        shlex.quote(f"{key}={claims.scenario_value(value)}")
        for key, value in recorded.items()
        if value != wanted.get(key)
    )


def commands(name: str, configs: Sequence[claims.Config]) -> list[str]:
    """The ``python -m experiments sweep`` commands that make an experiment's result files (rerunning one
    skips its finished trials): one per budget, evaluation schedule, scenario and seed set."""
    experiment = EXPERIMENTS[name]
    groups: dict[tuple[Any, ...], tuple[list[str], set[float]]] = {}
    for config in configs:
        first = config.results[0]
        spec = first["spec"]
        trained = config.algo not in UNTRAINED
        seeds = tuple(sorted({int(r["spec"]["seed"]) for r in config.results}))
        key = (
            int(spec["timesteps"]) if trained else 0,
            int(spec["eval_every"]) if trained else 0,
            int(first["checkpoint_every"]) if trained else 0,
            int(spec["eval_episodes"]),
            int(spec["eval_seed_start"]),
            _env_flags(name, config),
            _param_flags(name, config) if trained else "",
            seeds,
        )
        token = config.label if experiment.variants or experiment.key is None else config.algo
        tokens, values = groups.setdefault(key, ([], set()))
        tokens.extend([token] if token not in tokens else [])
        values.update([config.value] if config.value is not None else [])
    lines = []
    for (timesteps, every, checkpoint, episodes, start, env, params, seeds), (tokens, values) in groups.items():
        line = f"python -m experiments sweep {name} --algos {' '.join(tokens)} --seeds {' '.join(map(str, seeds))}"
        line += f" --values {' '.join(f'{v:g}' for v in sorted(values))}" if values else ""
        line += f" --timesteps {timesteps} --eval-every {every}" if timesteps else ""
        line += f" --checkpoint-every {checkpoint}" if checkpoint else ""
        line += f" --eval-episodes {episodes}" if episodes != 10 else ""
        line += f" --eval-seed-start {start}" if start != EVAL_SEED_BASE else ""
        lines.append(line + (f" --env {env}" if env else "") + (f" --param {params}" if params else ""))
    return lines


def made_under_other_defaults(name: str, configs: Sequence[claims.Config]) -> list[str]:
    """The configurations whose files were made under other defaults than the experiment resolves today, each
    as ``label (`the --env / --param values its command needs`)``."""
    made = []
    for config in configs:
        env = _env_flags(name, config)
        params = _param_flags(name, config) if config.algo not in UNTRAINED else ""
        flags = " ".join([*([f"--env {env}"] if env else []), *([f"--param {params}"] if params else [])])
        if flags:
            made.append(f"{config.label} (`{flags}`)")
    return made


def _other_defaults_note(name: str, configs: Sequence[claims.Config]) -> list[str]:
    made = made_under_other_defaults(name, configs)
    if not made:
        return []
    return [
        "",
        f"**Made under other defaults** ({len(made)} of {len(configs)} configurations): {'; '.join(made)}. Each "
        "was made with these values where the experiment's command resolves others today (a default changed "
        "since), so it is not the configuration the experiment declares now; the same command with `--replace` "
        "retrains it.",
    ]


def _cell(value: Mapping[str, float], key: str = "mean") -> str:
    return f"{value[key]:.2f} [{value[f'{key}_low']:.2f}, {value[f'{key}_high']:.2f}]"


def _t_cell(value: Mapping[str, float]) -> str:
    if np.isnan(value["t_low"]):
        return "-"
    return f"[{value['t_low']:.2f}, {value['t_high']:.2f}]"


def _short(commit: str) -> str:
    return commit[:10] + ("+dirty" if commit.endswith("+dirty") else "")


def experiment_table(configs: Sequence[claims.Config]) -> list[str]:
    """Markdown rows: one per configuration, every statistic over its n seeds."""
    lines = [
        "| configuration | value | n seeds | slots | reward mean [bootstrap 95% CI] | reward t-interval | "
        "reward per seed | reward IQM [95% CI] | sum rate Mbit/s | energy kJ | convergence gate | train s/run | "
        "commit |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    gate_of = {gate.label: gate for gate in claims.gates(configs, configs)}
    for c in configs:
        gate = gate_of.get(c.label)
        gate_cell = "-" if gate is None else "pass" if gate.passed else verdicts.failures(gate)
        reward, rate, energy = (c.interval(metric) for metric in ("episode_reward", "rate_mbps", "energy_kj"))
        seconds = np.mean([float(r["train_seconds"]) for r in c.results])
        commits = ", ".join(sorted({_short(str(r["commit"])) for r in c.results}))
        value = "-" if c.value is None else f"{c.value:g}"
        per_seed = ", ".join(f"{v:.1f}" for v in reward["values"])
        lines.append(
            f"| {c.label} | {value} | {reward['n']} | {int(c.results[0]['spec']['timesteps']):,} | "
            f"{_cell(reward)} | {_t_cell(reward)} | {per_seed} | {_cell(reward, 'iqm')} | {_cell(rate)} | "
            f"{_cell(energy)} | {gate_cell} | {seconds:.0f} | {commits} |"
        )
    return lines


def _preamble(shown: Path, total: int) -> list[str]:
    """The page's opening: where it comes from, the statistics and the verdict rules."""
    return [
        "# Results",
        "",
        "Generated by `make report` (`python -m experiments report --docs docs`) from the result files under "
        f"`{shown}/` ({total} trials; one `result.json` per trial, written by `python -m experiments sweep`). "
        "Do not edit by hand: rerun the command.",
        "",
        "Statistics ([docs/statistics.md](statistics.md)): the unit of evidence is the training seed (one "
        "independent training run). Each seed's evaluation episodes (the env seeds 100000.. that every policy "
        "is evaluated on) are averaged within it, and every point estimate and 95% CI is over those per-seed "
        "scores: rliable's percentile bootstrap over seeds "
        f"({stats.REPS:,} resamples, seeded) and, beside it, Student's t-interval; n is the number of seeds. "
        "Differences and relative gains resample the two configurations' seeds independently and give Welch's "
        "t-interval (delta method for a gain) and p-value. The CIs are conditional on the fixed evaluation "
        "episodes; Random's seed is its action seed, and the scripted references are deterministic, so their "
        "CI is a point. Rewards are the final deterministic evaluation's team episode rewards (eq. 21).",
        "",
        "## Claims of Sec. VI-C",
        "",
        "Verdict rules ([docs/statistics.md](statistics.md)): a claim about trained policies is judged only "
        f"from configurations with at least {stats.MIN_SEEDS} seeds (else *too few seeds*) that pass the "
        "convergence gate: over the last 20% of the run the mean evaluation curve changes by less than the "
        "half-width of its last point's t-interval, and the mean final reward is above the strongest scripted "
        "reference run beside it (else *not converged at this budget*). Past the gate, an effect's decision "
        "interval is the union of its bootstrap CI and its t-interval: *reproduced* when it excludes zero in "
        "the claimed direction and contains the claimed size; *contradicted* when it excludes the claimed size "
        "(or, for a direction alone, lies wholly on the other side of zero); *inconclusive* otherwise; *not "
        "run*: no result files. Budgets: seeds x training slots per run; the paper trains N_E = "
        f"{claims.PAPER_BUDGET_EPISODES:,} episodes (its episode length is not given; this project's episodes "
        "have 100 slots). "
        "Readings of the paper's wording: rewards are final evaluation rewards; *speed* is the area under the "
        "training curve (the mean training-episode reward over the run); HMCD *best* in energy means the "
        "lowest energy; the energy growth with N_M holds for any policy and is judged from the scripted "
        "references; the N_M and N_S claims, which depend on the direct path, are checked on the default "
        "scenario and with `direct_blockage_db=10` (experiments `*_blocked`); an N_S gain is measured from "
        "the smallest to the largest N_S run (60 -> 100 at the defaults).",
        "",
    ]


def claims_table(rows: Sequence[claims.ClaimRow]) -> list[str]:
    """The claims table with a count of its verdicts."""
    counts = {v: sum(r.verdict == v for r in rows) for v in verdicts.VERDICTS}
    summary = ", ".join(f"{n} {verdict}" for verdict, n in counts.items() if n)
    return [
        f"{len(rows)} claims: {summary}.",
        "",
        "| claim (paper) | scenario | measured: value [bootstrap 95% CI], t [t-interval], p | budget | "
        "convergence gate | verdict |",
        "|---|---|---|---|---|---|",
        *(f"| {r.claim} | {r.scenario} | {r.measured} | {r.budget} | {r.gate} | **{r.verdict}** |" for r in rows),
    ]


def experiment_section(
    name: str,
    results: Sequence[dict[str, Any]],
    sets: dict[str, list[Any]],
    reported: str,
    configs: Sequence[claims.Config],
    figures_dir: Path,
) -> tuple[list[str], list[Path]]:
    """One experiment's section (its tables per evaluation set, the commands, the swarms' table) and figures."""
    commits = sorted({str(r["commit"]) for r in results})
    hours = sum(float(r["total_seconds"]) for r in results) / 3600
    lines = [
        f"{len(results)} trials, code {', '.join(commits)}, {hours:.2f} CPU hours in all. "
        f"Scenario (apart from the swept values): {claims.scenario_label(name, configs)}. "
        f"Claims and figures use the {reported} seeds.",
    ]
    for set_name, items in sets.items():
        shown_configs = configs if set_name == reported else claims.configurations(name, items)
        lines += [
            "",
            f"{EVALUATION_SET_TITLES[set_name]} ({len(items)} trials):",
            "",
            *experiment_table(shown_configs),
            *_other_defaults_note(name, shown_configs),
            "",
            "The commands that made these files (rerunning one skips its finished trials):",
            "",
            "```",
            *commands(name, shown_configs),
            "```",
        ]
    paths = figures(name, configs, figures_dir)
    if EXPERIMENTS[name].kind == CONVERGENCE:
        drawn, table = approach(name, configs, figures_dir)
        paths += [drawn] if drawn is not None else []
        lines += ["", "Where the swarms went (the recorded evaluation episode, mean over seeds):", "", *table]
    return [*lines, "", *(f"![{p.stem}](figures/{p.name})" for p in paths)], paths


def build_report(results_root: Path, docs: Path) -> dict[str, Any]:
    """Write ``docs/results.md`` and ``docs/figures/*.png`` from the result files; return what was written."""
    results = load_results(results_root)
    sets = {name: claims.evaluation_sets(items) for name, items in results.items()}
    reported = {name: next(iter(found)) for name, found in sets.items()}  # held-out when there are any
    configs_of = {name: claims.configurations(name, sets[name][reported[name]]) for name in results}
    rows = claims.all_claims(configs_of, reported)
    written: dict[str, Any] = {"markdown": str(docs / "results.md"), "figures": {}, "claims": [vars(r) for r in rows]}
    try:
        shown = results_root.resolve().relative_to(ROOT)
    except ValueError:
        shown = results_root
    lines = [*_preamble(shown, sum(len(v) for v in results.values())), *claims_table(rows)]
    stale = {name: len(made_under_other_defaults(name, configs)) for name, configs in configs_of.items()}
    if any(stale.values()):
        counts = ", ".join(f"{name} {count}" for name, count in stale.items() if count)
        lines += [
            "",
            f"The claims read {sum(stale.values())} configurations made under other defaults than their experiments "
            f"declare today ({counts}); each section below names them.",
        ]
    for name, experiment in REPORTED.items():
        lines += ["", f"## {name} ({experiment.figure})", ""]
        if name not in results:
            lines.append(f"not run (no result files under `{shown}/{name}/`)")
            continue
        section, paths = experiment_section(
            name, results[name], sets[name], reported[name], configs_of[name], docs / "figures"
        )
        lines += [*section, *scale_section(name, configs_of[name], results_root / "references")]
        written["figures"][name] = [str(p) for p in paths]
    docs.mkdir(parents=True, exist_ok=True)
    (docs / "results.md").write_text("\n".join(lines) + "\n")
    return written
