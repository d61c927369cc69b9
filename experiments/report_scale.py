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

from experiments import claims

#: The experiments whose held-out configurations are set against a scenario's oracles: experiment -> scenario.
SCALED_EXPERIMENTS = {
    "convergence": "default",
    "convergence_exact": "default_exact",
    "residual": "default",
    "residual_blocked": "blocked",
    "residual_moves": "default",
}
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


def scale_section(name: str, configs: Sequence[claims.Config], references: Path) -> list[str]:
    """The scale paragraph of experiment ``name`` ([] when it has no scenario with oracle bounds)."""
    scenario = SCALED_EXPERIMENTS.get(name)
    if scenario is None or not oracle_file(references, scenario).is_file():
        return []
    oracle = json.loads(oracle_file(references, scenario).read_text())
    seeds = [int(s) for s in next(iter(oracle["oracles"].values()))["seeds"]]
    return [
        "",
        f"The scale, from Random to the oracle bounds (`{oracle_file(references, scenario).name}`, "
        f"{oracle['options']['draws']} channel draws per candidate for the causal one), on the oracles' "
        f"evaluation episodes {seeds[0]}-{seeds[-1]} only ({len(seeds)} episodes: each configuration's seeds "
        "averaged over exactly these):",
        "",
        *scale_table(configs, oracle),
    ]
