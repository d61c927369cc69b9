"""The strongest scripted references and two oracle bounds, per scenario (docs/references.md).

The four steps, each a subcommand of the ``references`` verb (:mod:`experiments.commands.references`):

- ``search`` (:func:`search`) tunes :class:`~star_ris_uvaa.scripted_family.FormationPolicy` with Optuna (TPE,
  seeded) on the TUNING episodes (env seeds from :data:`~experiments.evaluation.EVAL_SEED_BASE`) and writes
  the best parameters per scenario into ``best_scripted``'s parameters file
  (:data:`~star_ris_uvaa.scripted_family.PARAMETERS_FILE`). It is resumable and cheap to rerun: a scenario
  already in the file is skipped unless ``--force`` (:func:`search_done`); ``--storage sqlite:///FILE``
  keeps the studies, so that a rerun with more ``--trials`` continues one.
- ``measure`` (:func:`measure`) evaluates ``hover``, ``toward_ris`` and ``best_scripted`` on the HELD-OUT
  episodes (env seeds from :data:`~experiments.evaluation.HELD_OUT_EVAL_SEED_BASE`) into
  ``results/references/<scenario>.json``.
- ``oracle`` (:func:`measure_oracles`) runs the full-knowledge and causal oracles (:mod:`star_ris_uvaa.oracle`)
  with each STAR-RIS controller on the first held-out episodes, with the references on the same episodes,
  into ``results/references/oracle_<scenario>.json``; every reference is reported as a share of each oracle.
- ``report`` (:func:`report`) prints the tables of those files (Markdown).

Scenarios (:data:`SCENARIOS`): ``default``, ``blocked`` (``direct_blockage_db=10``), ``uav<N>`` and
``ris<N_S>`` (the swept values of the ``uav_count`` and ``ris_size`` experiments), each also ``..._blocked``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.evaluation import EVAL_SEED_BASE, HELD_OUT_EVAL_SEED_BASE, eval_seeds, evaluate, summarise
from experiments.provenance import git_commit, write_json_atomically
from sb3_hmcd.callbacks import EpisodeMetrics
from star_ris_uvaa.oracle import ORACLE_KINDS, SlotOracle
from star_ris_uvaa.scripted import make_scripted_policy
from star_ris_uvaa.scripted_family import (
    PARAMETERS_FILE,
    SHAPES,
    BestScriptedPolicy,
    FormationParameters,
    FormationPolicy,
    found_parameters,
    scenario_key,
)

BLOCKED: dict[str, Any] = {"direct_blockage_db": 10.0}
#: Scenario name -> ScenarioConfig overrides (the scenarios of the experiments).
SCENARIOS: dict[str, dict[str, Any]] = {"default": {}, "blocked": dict(BLOCKED)}
for _n in (4, 12, 16):
    SCENARIOS[f"uav{_n}"] = {"n_uavs": _n}
    SCENARIOS[f"uav{_n}_blocked"] = {"n_uavs": _n, **BLOCKED}
for _ris_rows in (7, 8, 9, 10):
    SCENARIOS[f"ris{10 * _ris_rows}"] = {"ris_rows": _ris_rows}
    SCENARIOS[f"ris{10 * _ris_rows}_blocked"] = {"ris_rows": _ris_rows, **BLOCKED}
#: The default and blocked scenarios under the exact spherical-wave array model (``array_model="exact"``).
SCENARIOS["default_exact"] = {"array_model": "exact"}
SCENARIOS["blocked_exact"] = {"array_model": "exact", **BLOCKED}
#: The references measured beside the oracles.
REFERENCE_NAMES = ("hover", "toward_ris", "best_scripted")
RESULTS = Path(__file__).resolve().parent.parent / "results" / "references"


def _config(env_kwargs: dict[str, Any]) -> star_ris_uvaa.ScenarioConfig:
    return gym.make(star_ris_uvaa.ENV_ID, **env_kwargs).unwrapped.config  # type: ignore[attr-defined, no-any-return]


def sample_parameters(trial: Any) -> FormationParameters:
    """One family member drawn by an Optuna trial (the search space of docs/references.md)."""
    aligned = trial.suggest_categorical("excitation_rule", ["full", "aligned"]) == "aligned"
    orbit = trial.suggest_categorical("hold", ["hover", "orbit"]) == "orbit"
    return FormationParameters(
        shape=trial.suggest_categorical("shape", list(SHAPES)),
        spacing_m=trial.suggest_float("spacing_m", 0.5, 2.0),
        anchor_x=trial.suggest_float("anchor_x", 0.0, 1.0),
        anchor_y=trial.suggest_float("anchor_y", 0.5, 1.0),
        anchor_z=trial.suggest_float("anchor_z", 0.0, 0.5),
        follow_k=trial.suggest_float("follow_k", 0.0, 1.0),
        follow_j=trial.suggest_float("follow_j", 0.0, 1.0),
        user_lead=trial.suggest_float("user_lead", 0.0, 1.5),
        approach_speed_mps=trial.suggest_float("approach_speed_mps", 5.0, 20.0),
        centre_speed_mps=trial.suggest_float("centre_speed_mps", 0.0, 10.0),
        orbit_speed_mps=trial.suggest_float("orbit_speed_mps", 2.0, 15.0) if orbit else 0.0,
        orbit_radius_m=trial.suggest_float("orbit_radius_m", 0.5, 8.0) if orbit else 2.0,
        excitation_threshold=trial.suggest_float("excitation_threshold", -0.9, 0.9) if aligned else -1.0,
        excitation_floor=trial.suggest_float("excitation_floor", 0.0, 1.0) if aligned else 1.0,
    )


def _trial_values(parameters: FormationParameters) -> dict[str, Any]:
    """The Optuna values that :func:`sample_parameters` turns into ``parameters`` (to enqueue a known member)."""
    values = dict(vars(parameters))
    del values["separation_yield"]  # not searched
    values["hold"] = "orbit" if parameters.orbit_speed_mps > 0 else "hover"
    values["excitation_rule"] = "aligned" if parameters.excitation_threshold > -1.0 else "full"
    dropped = (() if values["hold"] == "orbit" else ("orbit_speed_mps", "orbit_radius_m")) + (
        () if values["excitation_rule"] == "aligned" else ("excitation_threshold", "excitation_floor")
    )
    return {key: value for key, value in values.items() if key not in dropped}


def search_done(name: str) -> str | None:
    """The parameters file's key of scenario ``name`` when ``best_scripted``'s parameters for it are already
    found (:func:`search` skips it then unless told otherwise), else ``None``."""
    key = scenario_key(_config(SCENARIOS[name]))
    return key if key in found_parameters() else None


def search(
    name: str, trials: int, episodes: int, storage: str | None = None, path: Path = PARAMETERS_FILE
) -> dict[str, Any]:
    """Tune the family on the tuning episodes of scenario ``name``; write and return its entry of ``path``.

    The study starts from the family's defaults and from every member already found for another scenario.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    env_kwargs = SCENARIOS[name]
    config, seeds = _config(env_kwargs), eval_seeds(episodes, EVAL_SEED_BASE)
    sampler = optuna.samplers.TPESampler(seed=0, n_startup_trials=min(20, trials))
    study = optuna.create_study(
        direction="maximize", sampler=sampler, study_name=f"best_scripted_{name}", storage=storage, load_if_exists=True
    )
    if not study.trials:
        starts = [FormationParameters()] + [
            FormationParameters(**e["parameters"]) for e in found_parameters(path).values()
        ]
        for parameters in starts:
            study.enqueue_trial(_trial_values(parameters), skip_if_exists=True)

    def objective(trial: Any) -> float:
        policy = FormationPolicy(config, sample_parameters(trial))
        return float(np.mean([e["episode_reward"] for e in evaluate(policy, env_kwargs, seeds)]))  # type: ignore[arg-type]

    start = time.perf_counter()
    finished = sum(trial.state.is_finished() for trial in study.trials)
    study.optimize(objective, n_trials=max(trials - finished, 0))
    best = sample_parameters(optuna.trial.FixedTrial(study.best_params))
    entry = {
        "scenario": env_kwargs,
        "parameters": vars(best),
        "tuning": {
            "episodes": episodes,
            "first_env_seed": EVAL_SEED_BASE,
            "mean_episode_reward": float(study.best_value),
            "trials": len(study.trials),
            "seconds": time.perf_counter() - start,
            "commit": git_commit(),
        },
    }
    scenarios = found_parameters(path)
    scenarios[scenario_key(config)] = entry
    write_json_atomically(path, {"format": 1, "scenarios": dict(sorted(scenarios.items()))})
    return entry


def oracle_episodes(
    env_kwargs: dict[str, Any], seeds: Sequence[int], kind: str, **options: Any
) -> list[dict[str, Any]]:
    """Episodes of a :class:`~star_ris_uvaa.oracle.SlotOracle` around ``best_scripted`` (or the family's
    defaults for a scenario without found parameters): per episode, the reward and the domain metrics."""
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    known = scenario_key(config) in found_parameters()
    oracle = SlotOracle(env, BestScriptedPolicy(config) if known else FormationPolicy(config), kind, **options)
    episodes = []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        oracle.reset(seed)
        metrics, total, truncated, excitation = EpisodeMetrics(), 0.0, False, []
        while not truncated:
            observation, reward, _, truncated, info = env.step(oracle.act(observation))
            total += float(reward)
            metrics.add(info)
            assert oracle.last_search is not None
            excitation.append(oracle.last_search.excitation)
        episodes.append(
            {"seed": seed, "episode_reward": total, **metrics.summary(), "excitation": np.array(excitation)}
        )
    env.close()
    return episodes


def episode_table(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """The summary and per-episode rewards kept in a results file."""
    summary = summarise(episodes)
    return {
        "episodes": len(episodes),
        "seeds": [int(e["seed"]) for e in episodes],
        "episode_reward": [round(float(e["episode_reward"]), 3) for e in episodes],
        "mean": {key: round(value["mean"], 4) for key, value in summary.items()},
    }


def measure(name: str, episodes: int, folder: Path = RESULTS) -> dict[str, Any]:
    """The references on the first ``episodes`` held-out episodes of scenario ``name`` (written to ``folder``)."""
    env_kwargs = SCENARIOS[name]
    seeds = eval_seeds(episodes, HELD_OUT_EVAL_SEED_BASE)
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    result: dict[str, Any] = {"scenario": name, "env_kwargs": env_kwargs, "commit": git_commit(), "references": {}}
    for reference in REFERENCE_NAMES:
        policy = make_scripted_policy(reference, env)
        result["references"][reference] = episode_table(evaluate(policy, env_kwargs, seeds))  # type: ignore[arg-type]
    write_json_atomically(folder / f"{name}.json", result)
    return result


def oracle_rows(env_kwargs: dict[str, Any], seeds: Sequence[int], kind: str, **options: Any) -> dict[str, Any]:
    """:func:`oracle_episodes` as a results file keeps them (:func:`episode_table`), with the wall time taken
    (``seconds``) and the mean chosen excitation weight (``mean_excitation``)."""
    start = time.perf_counter()
    found = oracle_episodes(env_kwargs, seeds, kind, **options)
    rows = episode_table(found)
    rows["seconds"] = round(time.perf_counter() - start, 1)
    rows["mean_excitation"] = round(float(np.mean([e["excitation"].mean() for e in found])), 4)
    return rows


def _shares(result: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Each reference's mean reward as a share of each oracle's (same episodes)."""
    reward = {name: rows["mean"]["episode_reward"] for name, rows in result["references"].items()}
    return {
        oracle: {name: round(value / rows["mean"]["episode_reward"], 4) for name, value in reward.items()}
        for oracle, rows in result["oracles"].items()
    }


def measure_oracles(
    name: str, episodes: int, controllers: Sequence[str], folder: Path = RESULTS, **options: Any
) -> dict[str, Any]:
    """Both oracles with each STAR-RIS controller, and the references, on the same held-out episodes.

    The file is rewritten after each oracle; an oracle already in it for the same episodes and options is not
    run again (a killed run resumes).
    """
    env_kwargs = SCENARIOS[name]
    seeds = eval_seeds(episodes, HELD_OUT_EVAL_SEED_BASE)
    path = folder / f"oracle_{name}.json"
    earlier = json.loads(path.read_text()) if path.exists() else {}
    kept = earlier.get("options") == options and earlier.get("references", {}).get("hover", {}).get("seeds") == seeds
    result: dict[str, Any] = {"scenario": name, "env_kwargs": env_kwargs, "commit": git_commit(), "options": options}
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    result["references"] = {
        reference: episode_table(evaluate(make_scripted_policy(reference, env), env_kwargs, seeds))  # type: ignore[arg-type]
        for reference in REFERENCE_NAMES
    }
    result["oracles"] = dict(earlier.get("oracles", {})) if kept else {}
    for controller in controllers:
        for kind in ORACLE_KINDS:
            label = f"{kind}_{controller}"
            if label in result["oracles"]:
                continue
            rows = oracle_rows({**env_kwargs, "ris_controller": controller}, seeds, kind, **options)
            result["oracles"][label] = rows
            print(f"{name}: oracle {label}: {rows['mean']['episode_reward']:.1f} ({rows['seconds']} s)")
            result["shares"] = _shares(result)
            write_json_atomically(path, result)
    result["shares"] = _shares(result)
    write_json_atomically(path, result)
    return result


def report(names: Sequence[str], folder: Path = RESULTS) -> str:
    """Markdown tables of the measured references and oracles of scenarios ``names`` (those with files)."""
    lines = ["| scenario | policy | episodes | reward | sum rate Mbit/s | energy kJ |", "|---|---|---|---|---|---|"]
    shares = [
        "| scenario | oracle | episodes | reward | " + " | ".join(REFERENCE_NAMES) + " |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in names:
        path = folder / f"{name}.json"
        if path.exists():
            for policy, rows in json.loads(path.read_text())["references"].items():
                mean = rows["mean"]
                lines.append(
                    f"| {name} | {policy} | {rows['episodes']} | {mean['episode_reward']:.1f} | "
                    f"{mean['rate_mbps']:.2f} | {mean['energy_kj']:.1f} |"
                )
        path = folder / f"oracle_{name}.json"
        if path.exists():
            data = json.loads(path.read_text())
            for oracle, rows in data["oracles"].items():
                share = " | ".join(f"{100 * data['shares'][oracle][n]:.0f}%" for n in REFERENCE_NAMES)
                lines.append(
                    f"| {name} | oracle {oracle} | {rows['episodes']} | {rows['mean']['episode_reward']:.1f} | "
                    f"{rows['mean']['rate_mbps']:.2f} | {rows['mean']['energy_kj']:.1f} |"
                )
                shares.append(
                    f"| {name} | {oracle} | {rows['episodes']} | {rows['mean']['episode_reward']:.1f} | {share} |"
                )
    return (
        "\n".join(lines)
        + "\n\nEach reference's mean reward as a share of each oracle's, same episodes:\n\n"
        + "\n".join(shares)
    )
