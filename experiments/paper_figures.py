"""The figure functions of :mod:`experiments.paper` (one per subcommand) and their :class:`Settings`.

Each function trains and evaluates what its figure needs with :mod:`experiments.paper_runs`, draws the
PNG with :mod:`experiments.plotting` and returns the report that :func:`experiments.paper.main` writes to
``results.json`` (``png`` and a printable ``table`` included). The registry
:data:`experiments.figures.FIGURES` names them: a new figure is a function here and one entry there.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from experiments.algorithms import COLOURS, LABELS, algorithm_class
from experiments.evaluation import eval_seeds, evaluate, format_table, pooled_summary, summarise
from experiments.paper_runs import Run, evaluate_run, reward_curves, train_run
from experiments.plotting import plot_convergence, plot_sweep, plot_trajectories_3d
from experiments.stats import curve_band, interval
from experiments.zoo_config import paper_timesteps
from sb3_hmcd.run_folders import load_args_yaml
from star_ris_uvaa.view import write_episode_html

#: Evaluation metrics of the sweeps: (key of :func:`experiments.evaluation.summarise`, axis label).
RATE = ("rate_mbps", "average sum rate (Mbit/s)")
ENERGY = ("energy_kj", "total UAV energy per episode (kJ)")


@dataclass
class Settings:
    """Everything one figure run depends on (written to its ``results.json``).

    :ivar figure: one of :data:`experiments.figures.FIGURES`.
    :ivar out: the figure's folder.
    :ivar timesteps: slots per training run; None = each algorithm's config ``n_timesteps``.
    :ivar seeds: training seeds.
    :ivar eval_episodes: deterministic evaluation episodes (env seeds shared by all policies).
    :ivar algos: rl_zoo3 names.
    :ivar values: swept values (learning rates, discount factors, N_M, N_S); empty when not a sweep.
    :ivar env_kwargs: scenario overrides.
    :ivar params: hyperparameter overrides of the learners.
    :ivar window: episodes of the moving average of the convergence curves.
    :ivar quick: the smoke setting.
    :ivar save_models: save every trained model under ``<out>/models``.
    :ivar model: trained model to plot (``trajectory``).
    :ivar eval_seed: env seed of the trajectory episode (None: the first evaluation seed).
    :ivar threads: torch threads.
    :ivar argv: the command line.
    """

    figure: str
    out: Path
    timesteps: int | None
    seeds: list[int]
    eval_episodes: int
    algos: list[str]
    values: list[float] = field(default_factory=list)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)
    window: int = 5
    quick: bool = False
    save_models: bool = False
    model: Path | None = None
    eval_seed: int | None = None
    threads: int = 1
    argv: list[str] = field(default_factory=list)

    def budget(self, algo: str) -> int:
        """Training slots of ``algo`` (the config's ``n_timesteps`` under ``--paper-budget``)."""
        return paper_timesteps(algo) if self.timesteps is None else self.timesteps

    def overrides(self, algo: str, **extra: Any) -> dict[str, Any]:
        """Hyperparameter overrides of ``algo`` (none for Random, which has no learner keys)."""
        return {} if algo == "random" else {**self.params, **extra}

    def to_json(self) -> dict[str, Any]:
        """The settings as plain JSON values."""
        report = asdict(self)
        report["out"], report["model"] = str(self.out), None if self.model is None else str(self.model)
        report["timesteps_per_algo"] = {algo: self.budget(algo) for algo in self.algos if algo != "random"}
        return report


def save_model(settings: Settings, run: Run, env_kwargs: dict[str, Any], tag: str = "") -> Path:
    """Save ``run.model`` as ``<out>/models/<algo><tag>_seed<k>.zip`` with its scenario beside it
    (``<same stem>.env_kwargs.json``, read back by ``trajectory --model``)."""
    path = settings.out / "models" / f"{run.algo}{tag}_seed{run.seed}.zip"
    path.parent.mkdir(parents=True, exist_ok=True)
    run.model.save(path)
    path.with_suffix(".env_kwargs.json").write_text(json.dumps(env_kwargs))
    return path


def saved_env_kwargs(model: Path) -> dict[str, Any]:
    """The scenario a saved model was trained on: ``<stem>.env_kwargs.json`` (written by :func:`save_model`)
    or, for an rl_zoo3 run folder, the ``env_kwargs`` of ``<run>/StarRisUvaa-v0/args.yml``; else ``{}``."""
    beside = model.with_suffix(".env_kwargs.json")
    if beside.is_file():
        return dict(json.loads(beside.read_text()))
    args = model.parent / star_ris_uvaa.ENV_ID / "args.yml"
    if args.is_file():
        # rl_zoo3 writes an OrderedDict and reads it back with yaml.UnsafeLoader; this reads it safely
        return dict(load_args_yaml(args).get("env_kwargs") or {})
    return {}


def seed_interval(episodes_per_seed: Sequence[list[dict[str, Any]]], key: str) -> dict[str, float]:
    """:func:`experiments.stats.interval` of ``key`` over the (seeds x evaluation episodes) of one configuration."""
    return interval(np.array([[float(e[key]) for e in episodes] for episodes in episodes_per_seed]))


def _progress(label: str, run: Run) -> None:
    """One line per finished run (long sweeps print as they go)."""
    if run.timesteps:
        print(f"  {label}, seed {run.seed}: {run.timesteps} slots in {run.train_seconds:.0f} s", flush=True)


# --------------------------------------------------------------------------- Fig. 2: convergence
def _convergence(settings: Settings, variants: Sequence[tuple[str, str, dict[str, Any]]], title: str) -> dict[str, Any]:
    """Train every ``(algo, label, hyperparameter overrides)`` on every seed; curves, evaluations, figure."""
    if not variants:
        raise SystemExit(f"{settings.figure} trains learners: add one of hmcd, masac, maddpg, sal to --algos")
    seeds = eval_seeds(settings.eval_episodes)
    curves: dict[str, Any] = {}
    evaluation: dict[str, Any] = {}
    seconds: dict[str, list[float]] = {}
    hyperparams: dict[str, Any] = {}
    models: list[str] = []
    for algo, label, extra in variants:
        histories, episodes, seconds[label] = [], [], []
        for seed in settings.seeds:  # one run alive at a time: its replay buffer goes with it
            run = train_run(algo, settings.env_kwargs, settings.budget(algo), seed, settings.overrides(algo, **extra))
            episodes.append(evaluate_run(run, settings.env_kwargs, seeds))
            _progress(label, run)
            if settings.save_models:
                tag = "".join(f"_{key}{value:g}" for key, value in extra.items())
                models.append(str(save_model(settings, run, settings.env_kwargs, tag)))
            histories.append(run.history)
            seconds[label].append(run.train_seconds)
            hyperparams[label] = run.hyperparams
        curves[label] = reward_curves(histories, settings.window)
        band = curve_band(np.asarray(curves[label]["smoothed_per_seed"]), reps=1000)
        curves[label]["reward_low"], curves[label]["reward_high"] = band["low"], band["high"]
        evaluation[label] = pooled_summary(episodes)
    baselines = {}
    if "random" in settings.algos:
        randoms = [train_run("random", settings.env_kwargs, 0, seed) for seed in settings.seeds]
        random_episodes = [evaluate_run(run, settings.env_kwargs, seeds) for run in randoms]
        evaluation["Random"] = pooled_summary(random_episodes)
        ci = seed_interval(random_episodes, "episode_reward")
        baselines["Random (evaluation)"] = {"mean": ci["mean"], "low": ci["mean_low"], "high": ci["mean_high"]}
    horizon = star_ris_uvaa.ScenarioConfig.from_kwargs(**settings.env_kwargs).horizon
    starts = sorted({int(params.get("learning_starts", 0)) for params in hyperparams.values()})
    vlines = {f"learning starts ({value} slots)": value / horizon + 0.5 for value in starts if value > 0}
    png = plot_convergence(
        {
            label: {"x": c["episodes"], "mean": c["reward_mean"], "low": c["reward_low"], "high": c["reward_high"]}
            for label, c in curves.items()
        },
        settings.out / f"{settings.figure}.png",
        baselines=baselines,
        vlines=vlines,
        colours=COLOURS,
        ylabel=f"episode reward (team, eq. 21; mean of {settings.window})",
        title=title,
    )
    lines = [f"{'run':<24}{'final training reward':>26}{'train s/run':>14}"]
    for label, curve in curves.items():
        lines.append(
            f"{label:<24}{curve['reward_mean'][-1]:>15.2f} +- {curve['reward_std'][-1]:<7.2f}"
            f"{np.mean(seconds[label]):>14.0f}"
        )
    table = "\n".join([*lines, format_table(evaluation, len(seeds) * len(settings.seeds))])
    return {
        "curves": curves,
        "evaluation": evaluation,
        "eval_seeds": seeds,
        "train_seconds": seconds,
        "hyperparams": hyperparams,
        "models": models,
        "vlines": vlines,
        "png": str(png),
        "table": table,
    }


def convergence(settings: Settings) -> dict[str, Any]:
    """Fig. 2(c): every learner of ``settings.algos`` with its config; Random as an evaluation line."""
    variants: list[tuple[str, str, dict[str, Any]]] = [
        (algo, LABELS[algo], {}) for algo in settings.algos if algo != "random"
    ]
    return _convergence(settings, variants, "Fig. 2(c): convergence (mean, 95% CI over seeds)")


def _hyperparameter_sweep(settings: Settings, key: str, symbol: str, panel: str) -> dict[str, Any]:
    learners = [algo for algo in settings.algos if algo != "random"]
    variants: list[tuple[str, str, dict[str, Any]]] = [
        (algo, f"{LABELS[algo] + ' ' if len(learners) > 1 else ''}{symbol}={value:g}", {key: value})
        for algo in learners
        for value in settings.values
    ]
    return _convergence(settings, variants, f"Fig. 2({panel}): convergence against {symbol}")


def learning_rate(settings: Settings) -> dict[str, Any]:
    """Fig. 2(a): HMCD with each learning rate of ``settings.values``."""
    return _hyperparameter_sweep(settings, "learning_rate", "lr", "a")


def discount(settings: Settings) -> dict[str, Any]:
    """Fig. 2(b): HMCD with each discount factor of ``settings.values``."""
    return _hyperparameter_sweep(settings, "gamma", "gamma", "b")


# --------------------------------------------------------------------------- Figs. 3-5: scenario sweeps
def _scenario_sweep(
    settings: Settings,
    scenario_of: Callable[[float], dict[str, Any]],
    xlabel: str,
    panels: Sequence[tuple[str, str]],
    title: str,
) -> dict[str, Any]:
    """Train and evaluate every algorithm at every swept value; grouped bars of the evaluation metrics."""
    seeds = eval_seeds(settings.eval_episodes)
    labels = [LABELS[algo] for algo in settings.algos]
    series: dict[str, dict[str, dict[str, list[float]]]] = {
        label: {key: {"mean": [], "std": [], "low": [], "high": []} for key, _ in panels} for label in labels
    }
    points: list[dict[str, Any]] = []
    for value in settings.values:
        env_kwargs = {**settings.env_kwargs, **scenario_of(value)}
        for algo, label in zip(settings.algos, labels):
            episodes, seconds, config = [], [], star_ris_uvaa.ScenarioConfig()
            for seed in settings.seeds:
                run = train_run(algo, env_kwargs, settings.budget(algo), seed, settings.overrides(algo))
                config = run.env_config  # read back from the env the model was built on
                episodes.append(evaluate_run(run, env_kwargs, seeds))
                seconds.append(run.train_seconds)
                _progress(f"{label}, {xlabel.split()[0]} = {value:g}", run)
                if settings.save_models and algo != "random":
                    save_model(settings, run, env_kwargs, f"_{xlabel.split()[0]}{value:g}")
            summary = pooled_summary(episodes)
            for key, _ in panels:
                ci = seed_interval(episodes, key)  # the bars' error bars: 95% CI over seeds
                series[label][key]["mean"].append(summary[key]["mean"])
                series[label][key]["std"].append(summary[key]["std"])
                series[label][key]["low"].append(ci["mean_low"])
                series[label][key]["high"].append(ci["mean_high"])
            points.append(
                {
                    "value": value,
                    "algo": algo,
                    "label": label,
                    "env_kwargs": env_kwargs,
                    "train_seconds": seconds,
                    "env_n_uavs": config.n_uavs,
                    "env_ris_rows": config.ris_rows,
                    "env_ris_cols": config.ris_cols,
                    "env_ris_elements": config.ris_rows * config.ris_cols,
                    "summary": summary,
                    "per_seed": {key: [summarise(e)[key]["mean"] for e in episodes] for key, _ in panels},
                }
            )
    png = plot_sweep(settings.values, series, settings.out / f"{settings.figure}.png", panels, xlabel, title, COLOURS)
    header = f"{'policy':<10}" + "".join(f"{f'{xlabel.split()[0]} = {value:g}':>24}" for value in settings.values)
    lines = [
        f"evaluation on {len(seeds)} episodes x {len(settings.seeds)} seed(s): "
        + ", ".join(name for _, name in panels),
        header,
    ]
    for label in labels:
        means = [series[label][key]["mean"] for key, _ in panels]
        cells = ["/".join(f"{values[i]:.2f}" for values in means) for i in range(len(settings.values))]
        lines.append(f"{label:<10}" + "".join(f"{cell:>24}" for cell in cells))
    return {
        "x": settings.values,
        "xlabel": xlabel,
        "series": series,
        "points": points,
        "eval_seeds": seeds,
        "png": str(png),
        "table": "\n".join(lines),
    }


def uav_count(settings: Settings) -> dict[str, Any]:
    """Figs. 3-4: sum rate and total UAV energy against N_M (``n_uavs`` = each of ``settings.values``)."""
    if any(value != int(value) or value < 1 for value in settings.values):
        raise SystemExit(f"N_M values {settings.values} must be positive integers")
    return _scenario_sweep(
        settings,
        lambda value: {"n_uavs": int(value)},
        "N_M (UAVs)",
        [RATE, ENERGY],
        "Figs. 3-4: sum rate and UAV energy against the number of UAVs",
    )


def ris_size(settings: Settings) -> dict[str, Any]:
    """Fig. 5: sum rate against N_S = ``ris_rows`` x ``ris_cols`` (columns fixed, 10 by default)."""
    cols = int(settings.env_kwargs.get("ris_cols", star_ris_uvaa.ScenarioConfig().ris_cols))
    bad = [value for value in settings.values if value % cols]
    if bad:
        raise SystemExit(f"N_S values {bad} are not multiples of ris_cols = {cols}")
    return _scenario_sweep(
        settings,
        lambda value: {"ris_rows": int(value) // cols, "ris_cols": cols},
        "N_S (STAR-RIS elements)",
        [RATE],
        "Fig. 5: sum rate against the STAR-RIS size",
    )


# --------------------------------------------------------------------------- Fig. 6: trajectories
def trajectory(settings: Settings) -> dict[str, Any]:
    """Fig. 6: one deterministic evaluation episode of ``settings.model`` (or of a briefly trained model)."""
    algo = settings.algos[0]
    if algo == "random":
        raise SystemExit("trajectory plots a trained policy: choose a learner with --algos")
    train_seconds = 0.0
    if settings.model is not None:
        env_kwargs = {**saved_env_kwargs(settings.model), **settings.env_kwargs}
        model = algorithm_class(algo).load(settings.model, device="cpu")
        source = settings.model
    else:
        env_kwargs = dict(settings.env_kwargs)
        run = train_run(algo, env_kwargs, settings.budget(algo), settings.seeds[0], settings.overrides(algo))
        model, train_seconds, source = run.model, run.train_seconds, save_model(settings, run, env_kwargs)
    env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
    config = env.unwrapped.config  # type: ignore[attr-defined]
    if model.observation_space.shape != env.observation_space.shape:
        raise SystemExit(
            f"model {source} expects observations {model.observation_space.shape}, the scenario "
            f"{env_kwargs} gives {env.observation_space.shape}: pass its n_uavs=... override"
        )
    seed = eval_seeds(1)[0] if settings.eval_seed is None else settings.eval_seed
    episode = evaluate(model, env_kwargs, [seed], record_folder=settings.out)[0]
    episode_file = episode.pop("episode_file")
    html = write_episode_html(
        episode_file,
        settings.out / f"{settings.figure}.html",
        title=f"{LABELS[algo]}, evaluation episode seed {seed} ({source})",
    )
    uavs, users = episode.pop("uav_positions"), episode.pop("user_positions")
    distance = np.linalg.norm(uavs[..., :2] - np.asarray(config.ris_center_m[:2]), axis=-1).mean(axis=1)
    png = plot_trajectories_3d(
        uavs,
        settings.out / f"{settings.figure}.png",
        area_x=config.uav_area_x_m,
        area_y=config.uav_area_y_m,
        altitude=config.uav_altitude_m,
        ris_center=tuple(config.ris_center_m),
        users=users,
        title=f"Fig. 6: {LABELS[algo]} trajectories, evaluation episode seed {seed} ({source})",
    )
    table = (
        f"{LABELS[algo]} episode (seed {seed}): reward {episode['episode_reward']:.2f}, sum rate "
        f"{episode['rate_mbps']:.3f} Mbit/s, energy {episode['energy_kj']:.1f} kJ; mean horizontal distance "
        f"to the STAR-RIS {distance[0]:.1f} m at the start, {distance[-1]:.1f} m at the end"
    )
    return {
        "model": str(source),
        "algo": algo,
        "env_kwargs": env_kwargs,
        "eval_seed": seed,
        "train_seconds": train_seconds,
        "episode": episode,
        "uav_positions": uavs.tolist(),
        "user_positions": users.tolist(),
        "mean_distance_to_ris_m": distance.tolist(),
        "flight_box": {"x": config.uav_area_x_m, "y": config.uav_area_y_m, "z": config.uav_altitude_m},
        "ris_center_m": list(config.ris_center_m),
        "png": str(png),
        "episode_file": episode_file,
        "html": str(html),
        "table": table,
    }
