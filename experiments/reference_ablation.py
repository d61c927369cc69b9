"""One of ``best_scripted``'s parameters changed, on the tuning and the held-out episodes of each scenario.

``python -m experiments references ablate --set FIELD=VALUE --scenario ...`` flies ``best_scripted`` as found
for each scenario and the same member of :class:`~star_ris_uvaa.scripted_family.FormationPolicy` with one
field of :class:`~star_ris_uvaa.scripted_family.FormationParameters` changed, on the same episodes: the tuning
ones (env seeds from :data:`~experiments.evaluation.EVAL_SEED_BASE`, on which a default is chosen) and the
held-out ones (from :data:`~experiments.evaluation.HELD_OUT_EVAL_SEED_BASE`, on which it is reported). Both
policies are deterministic, so the episode is the unit: the differences are paired by env seed, with a
t-interval over episodes. The file ``results/references/ablation_<field>.json`` keeps one entry per scenario
and value (a rerun replaces that entry only).

The family's ``separation_yield`` was chosen this way: ``--set separation_yield=false`` measures what the yield
adds (docs/references.md).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from experiments.evaluation import EVAL_SEED_BASE, HELD_OUT_EVAL_SEED_BASE, eval_seeds, evaluate
from experiments.provenance import git_commit, write_json_atomically
from experiments.references import RESULTS, SCENARIOS, _config, episode_table
from experiments.stats import t_interval
from star_ris_uvaa.scripted_family import BestScriptedPolicy, FormationParameters, FormationPolicy

#: The two episode sets of every entry: name -> first env seed.
EPISODE_SETS = {"tuning": EVAL_SEED_BASE, "held_out": HELD_OUT_EVAL_SEED_BASE}


def parse_setting(text: str) -> tuple[str, Any]:
    """``"FIELD=VALUE"`` as ``(field, value)``: ``true`` / ``false`` as bools, numbers as floats, anything else
    as a string; the field must be one of :class:`FormationParameters`'.

    :raises ValueError: naming the setting when it has no ``=`` or an unknown field.
    """
    field, equals, raw = text.partition("=")
    fields = sorted(spec.name for spec in dataclasses.fields(FormationParameters))
    if not equals or field not in fields:
        raise ValueError(f"--set must be FIELD=VALUE with FIELD one of {fields}, got {text!r}")
    value: Any = raw
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    else:
        with contextlib.suppress(ValueError):
            value = float(raw)
    FormationParameters(**{field: value})  # raises naming the field
    return field, value


def ablation_file(field: str, folder: Path = RESULTS) -> Path:
    """Where :func:`measure_ablation` keeps the entries of ``field``."""
    return folder / f"ablation_{field}.json"


def _rewards(policy: FormationPolicy, env_kwargs: dict[str, Any], seeds: Sequence[int]) -> list[float]:
    """The episode rewards as a results file keeps them (:func:`~experiments.references.episode_table`)."""
    return episode_table(evaluate(policy, env_kwargs, seeds))["episode_reward"]  # type: ignore[arg-type, no-any-return]


def measure_ablation(name: str, field: str, value: Any, episodes: int = 20, folder: Path = RESULTS) -> dict[str, Any]:
    """``best_scripted`` and the member with ``field = value`` on both episode sets of scenario ``name``.

    :param name: a scenario of :data:`~experiments.references.SCENARIOS` (``best_scripted``'s parameters: those
        found for it, or for the nearest scenario, as :class:`BestScriptedPolicy` falls back).
    :param field: a field of :class:`FormationParameters`; ``value`` its new value (validated by the class).
    :param episodes: episodes per set, at least 2 (the differences need a spread).
    :param folder: where :func:`ablation_file` lies.
    :return: the scenario's entry (also written, atomically, into the file).
    :raises ValueError: for an unknown scenario, too few episodes, or an invalid value (naming the field).
    """
    if name not in SCENARIOS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIOS)}, got {name!r}")
    if episodes < 2:
        raise ValueError(f"episodes must be >= 2 (the differences need a spread), got {episodes}")
    env_kwargs = SCENARIOS[name]
    config = _config(env_kwargs)
    found = BestScriptedPolicy(config)
    changed = FormationPolicy(config, dataclasses.replace(found.parameters, **{field: value}))
    entry: dict[str, Any] = {
        "scenario": name,
        "env_kwargs": env_kwargs,
        "best_scripted": {field: getattr(found.parameters, field)},
        "changed": {field: value},
        "commit": git_commit(),
    }
    for label, start in EPISODE_SETS.items():
        seeds = eval_seeds(episodes, start)
        entry[label] = {
            "seeds": seeds,
            "best_scripted": _rewards(found, env_kwargs, seeds),
            "changed": _rewards(changed, env_kwargs, seeds),
        }
    path = ablation_file(field, folder)
    data: dict[str, Any] = json.loads(path.read_text()) if path.exists() else {"field": field, "entries": {}}
    data["entries"][f"{name}, {field}={value}"] = entry
    write_json_atomically(path, data)
    return entry


def ablation_report(field: str, folder: Path = RESULTS) -> str:
    """A Markdown table of the file of ``field``: per scenario and episode set, ``best_scripted``'s mean, the
    changed member's, their paired difference (changed minus found, t-interval over episodes) and how many
    episodes moved either way."""
    data = json.loads(ablation_file(field, folder).read_text())
    lines = [
        f"| scenario | `{field}` found -> changed | episodes | `best_scripted` | changed | changed minus found "
        "[t-interval] | episodes lower / higher |",
        "|---|---|---|---|---|---|---|",
    ]
    for entry in data["entries"].values():
        for label in EPISODE_SETS:
            rows = entry[label]
            found, changed = np.asarray(rows["best_scripted"]), np.asarray(rows["changed"])
            difference = changed - found
            low, high = t_interval(difference)
            lines.append(
                f"| {entry['scenario']} | {entry['best_scripted'][field]} -> {entry['changed'][field]} | "
                f"{label.replace('_', '-')} {rows['seeds'][0]}-{rows['seeds'][-1]} | {found.mean():.1f} | "
                f"{changed.mean():.1f} | {difference.mean():+.1f} [{low:+.1f}, {high:+.1f}] | "
                f"{int(np.sum(difference < -1e-6))} / {int(np.sum(difference > 1e-6))} |"
            )
    return "\n".join(lines)
