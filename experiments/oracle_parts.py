"""Where the causal oracle's margin over ``best_scripted`` comes from: the choice of move, or the excitation.

The causal oracle of :mod:`star_ris_uvaa.oracle` searches each slot over a few moves (``best_scripted``'s move
toward its line for the users' predicted positions, the same for their observed positions and, once formed,
hovering) and then over the excitation weights of the best move. :func:`measure_parts` runs it whole and with
one of the two searches taken away, with ATSO on the STAR-RIS side, beside ``best_scripted`` on the same
held-out episodes:

- ``causal_atso``: both searches (the bound of ``python -m experiments references oracle``);
- ``causal_atso_moves``: the move search only (``passes=0``: full excitation, as ``best_scripted`` flies);
- ``causal_atso_excitation``: the excitation search only, on ``best_scripted``'s own move
  (``moves=("formation_predicted",)``).

With ``passes=0`` and ``best_scripted``'s move alone the oracle flies ``best_scripted`` exactly
(``tests/test_oracle.py``), so each part's difference to ``best_scripted`` is what that search adds. The
episode is the unit of these differences (``best_scripted`` is deterministic and the oracle's own draws are
seeded by the episode), paired by env seed. ``python -m experiments references parts --scenario default``
writes ``results/references/oracle_parts_<scenario>.json``, rewritten after each part: a killed run resumes
from the parts that finished (for the same episodes and draws; other ones start the file again).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.evaluation import HELD_OUT_EVAL_SEED_BASE, eval_seeds, evaluate
from experiments.provenance import git_commit, write_json_atomically
from experiments.references import RESULTS, SCENARIOS, episode_table, oracle_rows
from experiments.stats import t_interval
from star_ris_uvaa.scripted import make_scripted_policy

#: Part label -> :class:`~star_ris_uvaa.oracle.SlotOracle` options (``kind="causal"``, ATSO).
PARTS: dict[str, dict[str, Any]] = {
    "causal_atso": {},
    "causal_atso_moves": {"passes": 0},
    "causal_atso_excitation": {"moves": ("formation_predicted",)},
}
#: What each part searches (the report's first column).
PART_TITLES = {
    "causal_atso": "moves and excitation (the causal oracle)",
    "causal_atso_moves": "moves only, full excitation",
    "causal_atso_excitation": "excitation only, on `best_scripted`'s move",
}


def parts_file(name: str, folder: Path = RESULTS) -> Path:
    """Where :func:`measure_parts` writes scenario ``name``'s file."""
    return folder / f"oracle_parts_{name}.json"


def measure_parts(name: str, episodes: int, draws: int = 3, folder: Path = RESULTS) -> dict[str, Any]:
    """The causal oracle whole and in parts, and ``best_scripted``, on the first ``episodes`` held-out episodes.

    :param name: a scenario of :data:`~experiments.references.SCENARIOS`.
    :param episodes: held-out episodes (env seeds from 200000), at least 2 (the differences need a spread).
    :param draws: fresh channel draws per candidate of the causal oracle.
    :param folder: where the file is written (rewritten after each part, so a killed run keeps what finished).
    """
    if name not in SCENARIOS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIOS)}, got {name!r}")
    if episodes < 2 or draws < 1:
        raise ValueError(f"episodes must be >= 2 and draws >= 1, got {episodes} and {draws}")
    env_kwargs = {**SCENARIOS[name], "ris_controller": "atso"}
    seeds = eval_seeds(episodes, HELD_OUT_EVAL_SEED_BASE)
    path = parts_file(name, folder)
    earlier = json.loads(path.read_text()) if path.exists() else {}
    kept = {
        label: rows
        for label, rows in earlier.get("parts", {}).items()
        if earlier.get("draws") == draws and rows["seeds"] == seeds
    }
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    reference = episode_table(evaluate(make_scripted_policy("best_scripted", env), env_kwargs, seeds))  # type: ignore[arg-type]
    env.close()
    result: dict[str, Any] = {
        "scenario": name,
        "env_kwargs": env_kwargs,
        "draws": draws,
        "commit": git_commit(),
        "best_scripted": reference,
        "parts": kept,
    }
    for label, options in PARTS.items():
        if label in kept:
            continue
        rows = oracle_rows(env_kwargs, seeds, "causal", draws=draws, **options)
        result["parts"][label] = rows
        print(f"{name}: {label}: {rows['mean']['episode_reward']:.1f} ({rows['seconds']} s)")
        write_json_atomically(path, result)
    write_json_atomically(path, result)
    return result


def parts_report(name: str, folder: Path = RESULTS) -> str:
    """A Markdown table of scenario ``name``'s file: each part's mean reward and its paired difference to
    ``best_scripted`` (mean over episodes, t-interval, share of the whole oracle's margin)."""
    data = json.loads(parts_file(name, folder).read_text())
    base = np.asarray(data["best_scripted"]["episode_reward"], dtype=float)
    whole = data["parts"].get("causal_atso")
    margin = float(np.mean(np.asarray(whole["episode_reward"]) - base)) if whole else float("nan")
    lines = [
        f"`best_scripted` on the {base.size} episodes: {base.mean():.1f} "
        f"(env seeds {data['best_scripted']['seeds'][0]}-{data['best_scripted']['seeds'][-1]}; "
        f"{data['draws']} channel draws per candidate)\n",
        "| the causal oracle's search | reward | minus `best_scripted` [t-interval over episodes] | share of the "
        "whole margin | mean I_m |",
        "|---|---|---|---|---|",
    ]
    for label, rows in data["parts"].items():
        difference = np.asarray(rows["episode_reward"], dtype=float) - base
        low, high = t_interval(difference)
        lines.append(
            f"| {PART_TITLES.get(label, label)} | {rows['mean']['episode_reward']:.1f} | "
            f"{difference.mean():+.1f} [{low:+.1f}, {high:+.1f}] | {100 * difference.mean() / margin:.0f}% | "
            f"{rows['mean_excitation']:.3f} |"
        )
    return "\n".join(lines)
