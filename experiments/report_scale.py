"""The scale of a scenario on docs/results.md: every learner and reference of an experiment beside the oracle
bounds, on the oracles' own evaluation episodes.

The oracles (:mod:`star_ris_uvaa.oracle`, ``python -m experiments references oracle``) are run on the first few
held-out episodes (``results/references/oracle_<scenario>.json``). Each configuration's reward is taken on
exactly those episodes: the mean over its seeds of each seed's mean over them. The shares divide by the oracle's
mean on the same episodes, so a learner, a reference and an oracle are compared on the same draws.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import star_ris_uvaa
from experiments import claims

#: The experiments whose held-out configurations are set against a scenario's oracles: experiment -> scenario.
SCALED_EXPERIMENTS = {
    "convergence": "default",
    "convergence_exact": "default_exact",
    "residual": "default",
    "residual_blocked": "blocked",
    "residual_moves": "default",
    "residual_credit": "default",
    "residual_credit_blocked": "blocked",
    "residual_credit_excitation": "default",
    "residual_excitation": "default",
    "update_rate": "default",
}
#: The swept experiments whose every value is a scenario of its own: experiment -> (the swept quantity's symbol,
#: the scenario name's prefix, its suffix); the default scenario's value is that scenario itself (``default``
#: or ``blocked``), every other value ``<prefix><value><suffix>`` (``uav4``, ``ris70_blocked``), the names of
#: ``experiments.references.SCENARIOS``.
SWEPT_EXPERIMENTS = {
    "uav_count": ("N_M", "uav", ""),
    "ris_size": ("N_S", "ris", ""),
    "uav_count_blocked": ("N_M", "uav", "_blocked"),
    "ris_size_blocked": ("N_S", "ris", "_blocked"),
}
_DEFAULTS = star_ris_uvaa.ScenarioConfig()
_DEFAULT_VALUES = {"N_M": float(_DEFAULTS.n_uavs), "N_S": float(_DEFAULTS.ris_rows * _DEFAULTS.ris_cols)}
#: The oracles a share is given against (the file's keys) and their column titles.
ORACLES = {"causal_atso": "causal oracle", "full_atso": "full-knowledge oracle"}


def oracle_file(references: Path, scenario: str) -> Path:
    """Where ``python -m experiments references oracle`` writes a scenario's oracle bounds."""
    return references / f"oracle_{scenario}.json"


def _reward_on(config: claims.Config, seeds: Sequence[int]) -> tuple[float, int] | None:
    """Mean over the configuration's seeds of each seed's mean reward on the episodes ``seeds`` (env seeds),
    and the number of its seeds; None when a file lacks one of those episodes."""
    means = []
    for result in config.results:
        rewards = {int(e["seed"]): float(e["episode_reward"]) for e in result["episodes"]}
        if not set(seeds) <= set(rewards):
            return None
        means.append(np.mean([rewards[s] for s in seeds]))
    return float(np.mean(means)), len(means)


def scale_table(configs: Sequence[claims.Config], oracle: Mapping[str, Any]) -> list[str]:
    """Markdown rows: each configuration's reward on the oracles' episodes and its share of each oracle, then the
    oracles, highest reward first."""
    seeds = [int(s) for s in next(iter(oracle["oracles"].values()))["seeds"]]
    bounds = {key: float(oracle["oracles"][key]["mean"]["episode_reward"]) for key in ORACLES}
    rows: list[tuple[float, str, str]] = []
    for config in configs:
        found = _reward_on(config, seeds)
        if found is None:
            continue
        reward, n = found
        kind = "learner" if config.trained else ("untrained" if config.algo == "random" else "scripted")
        rows.append((reward, f"{config.label} ({kind})", str(n)))
    rows += [(bounds[key], f"{title} (`{key}`)", "-") for key, title in ORACLES.items()]
    shares_header = " | ".join(f"share of the {title}" for title in ORACLES.values())
    lines = [f"| policy | seeds | reward on these episodes | {shares_header} |"]
    lines.append("|---|---|---|" + "---|" * len(ORACLES))
    for reward, label, count in sorted(rows, reverse=True):
        shares = " | ".join(f"{100 * reward / bounds[key]:.0f}%" for key in ORACLES)
        lines.append(f"| {label} | {count} | {reward:.1f} | {shares} |")
    return lines


def swept_scenario(name: str, value: float) -> str:
    """The scenario (an oracle file's name) of value ``value`` of the swept experiment ``name``
    (:data:`SWEPT_EXPERIMENTS`): ``uav_count`` at N_M = 4 is ``uav4``, at the default N_M = 8 ``default``."""
    symbol, prefix, suffix = SWEPT_EXPERIMENTS[name]
    if value == _DEFAULT_VALUES[symbol]:
        return "blocked" if suffix else "default"
    return f"{prefix}{value:g}{suffix}"


def scale_section(name: str, configs: Sequence[claims.Config], references: Path) -> list[str]:
    """The scale paragraph of experiment ``name`` ([] when it has no scenario with oracle bounds); for a swept
    experiment one per value whose scenario has them and whose configurations ran on the oracles' episodes."""
    if name in SWEPT_EXPERIMENTS:
        symbol = SWEPT_EXPERIMENTS[name][0]
        values = sorted({config.value for config in configs if config.value is not None})
        lines: list[str] = []
        for value in values:
            at_value = [config for config in configs if config.value == value]
            lines += _scale_paragraph(swept_scenario(name, value), at_value, references, f"**{symbol} = {value:g}.** ")
        return lines
    scenario = SCALED_EXPERIMENTS.get(name)
    return [] if scenario is None else _scale_paragraph(scenario, configs, references)


def _scale_paragraph(scenario: str, configs: Sequence[claims.Config], references: Path, lead: str = "") -> list[str]:
    """The scale of ``configs`` against the oracle file of ``scenario``; [] without the file, while the file
    lacks one of :data:`ORACLES` (an oracle run still under way writes the file after each oracle), or when no
    configuration has the oracles' episodes (the table would hold the oracles alone)."""
    if not oracle_file(references, scenario).is_file():
        return []
    oracle = json.loads(oracle_file(references, scenario).read_text())
    if not set(ORACLES) <= set(oracle.get("oracles", {})):
        return []
    seeds = [int(s) for s in next(iter(oracle["oracles"].values()))["seeds"]]
    if not any(_reward_on(config, seeds) is not None for config in configs):
        return []
    return [
        "",
        f"{lead}The scale, from Random to the oracle bounds (`{oracle_file(references, scenario).name}`, "
        f"{oracle['options']['draws']} channel draws per candidate for the causal one), on the oracles' "
        f"evaluation episodes {seeds[0]}-{seeds[-1]} only ({len(seeds)} episodes: each configuration's seeds "
        "averaged over exactly these):",
        "",
        *scale_table(configs, oracle),
    ]
