"""The experiments, each declared once: the paper's figures and the studies (the registry
:data:`~experiments.sweep_specs.EXPERIMENTS`).

An :class:`Experiment` holds everything its commands need: the swept quantity and its default and
``--quick`` values, the policies, the default budget and seeds, and what its figure draws from the result
files (:attr:`Experiment.kind`, :attr:`Experiment.panels`). ``python -m experiments sweep`` (on Ray) and
``python -m experiments figure`` (in-process, then the figure) run its trials, each a
:class:`~experiments.trial.TrialSpec`, and :mod:`experiments.report` draws its figures.

Every experiment crosses its configurations (algorithm x swept value, or the ablation's variants) with the
seeds. Labels are file-name safe (``hmcd``, ``hmcd_lr=0.003``, ``maddpg_N_M=8``, ``hmcd_no_attention``):
a trial's result lands in ``<results>/<experiment>/<label>/seed_<s>/result.json``.
:meth:`Experiment.value_of` reads the swept value back from a spec, which is how
:mod:`experiments.report` groups result files without any other index.

=========================  ============  ===================================================================
experiment                 paper         configurations
=========================  ============  ===================================================================
``convergence``            Fig. 2(c)     HMCD, MASAC, MADDPG, SAL trained; Random, hover, toward_ris evaluated
``convergence_no_hold``    Fig. 2(c)     ``convergence`` with 17f left to eq. 21's collision penalty (no hold)
``convergence_paper``      Fig. 2(c)     ``convergence`` with the paper as written (``preset="paper"``: polar
                                         actions, eq. 21's penalties, one critic, eq. 29 over the run, no clamp)
``convergence_penalty``    Fig. 2(c)     ``convergence`` with eq. 21's penalties (Cartesian actions, twin critics)
``convergence_exact``      Fig. 2(c)     ``convergence`` under the exact array model (``array_model="exact"``:
                                         each UAV's own spherical wave instead of eq. 3's far field)
``lr``                     Fig. 2(a)     HMCD with learning rates 7e-4, 3e-3, 1e-4; the references once
``gamma``                  Fig. 2(b)     HMCD with discount factors 0.90, 0.99, 0.999; the references once
``uav_count``              Figs. 3-4     the five and the two scripted references at N_M = 4, 8, 12, 16
``ris_size``               Fig. 5        the same at N_S = 60, 70, 80, 90, 100 (``ris_rows`` x 10 columns)
``uav_count_blocked``      Figs. 3-4     ``uav_count`` with ``direct_blockage_db=10`` (weak direct links)
``ris_size_blocked``       Fig. 5        ``ris_size`` with ``direct_blockage_db=10``
``ablation``               Sec. VI       HMCD, without attention, without eq. 29, without both, with a
                                         ``cophase`` or a ``fixed`` STAR-RIS for ATSO; best_scripted, hover,
                                         toward_ris and Random references
``learning_ab``            -             HMCD's open choices one at a time (action frame, hidden sizes, eq. 29,
                                         infeasible reward, reward scale, updates per slot); the references
``credit``                 -             HMCD with the difference rewards and the phases observed against
                                         HMCD as shipped, held-out seeds; the references
``residual``               -             the four learners in the residual frame on ``best_scripted`` (5 mm),
                                         held-out seeds; the references
``residual_blocked``       -             ``residual`` with ``direct_blockage_db=10``
``residual_moves``         -             ``residual`` with no excitation residual (the learners correct the
                                         moves, ``best_scripted``'s excitation flown as it is)
``residual_credit``        -             ``residual_moves`` with each UAV's difference reward as its critic's
                                         reward and its phases toward the users observed
                                         (``residual_credit_blocked``: with ``direct_blockage_db=10``;
                                         ``residual_credit_excitation``: with the excitation residual)
``residual_excitation``    -             the four learners on the excitation alone (``best_scripted``'s moves
                                         flown as they are) with the credit pair and gamma = 0, held-out
                                         seeds; the references
``update_rate``            -             HMCD and MASAC at one gradient step a slot and at one every second
                                         slot (``train_freq`` 1 and 2), held-out seeds; the references
``trajectory``             Fig. 6        HMCD's recorded evaluation episode, drawn in 3D (not in the report)
=========================  ============  ===================================================================
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import star_ris_uvaa
from experiments.algorithms import SWEEP_ALGOS, UNTRAINED
from experiments.evaluation import EVAL_SEED_BASE
from experiments.presets import check_preset, preset_hyperparams, preset_scenario
from experiments.trial import TrialSpec
from experiments.variants import (
    ABLATION,
    BLOCKED,
    CREDIT,
    LEARNING_AB,
    PENALTY,
    RESIDUAL,
    RESIDUAL_CREDIT,
    RESIDUAL_CREDIT_EXCITATION,
    RESIDUAL_EXCITATION,
    RESIDUAL_MOVES,
    SEPARATION_PENALTY,
    UPDATE_RATE,
    Variant,
)
from experiments.zoo_config import paper_timesteps

#: ``--quick``: the tiny scenario and learner settings of the tests (seconds per trial).
QUICK_SCENARIO: dict[str, Any] = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
QUICK_PARAMS: dict[str, Any] = {"learning_starts": 50, "batch_size": 32, "buffer_size": 2000}
QUICK_TIMESTEPS = 100
#: What an experiment's figure draws from its result files (:attr:`Experiment.kind`): training curves with the
#: references' evaluation rewards, and for :data:`CONVERGENCE` also the swarms' top views and approach (and
#: the convergence claims); grouped bars of :attr:`Experiment.panels`; one episode in 3D (not in the report).
CONVERGENCE, CURVES, BARS, TRAJECTORY = "convergence", "curves", "bars", "trajectory"
KINDS = (CONVERGENCE, CURVES, BARS, TRAJECTORY)
#: A panel of a bar figure: (evaluation metric, axis label).
Panel = tuple[str, str]
RATE: Panel = ("rate_mbps", "average sum rate (Mbit/s)")
ENERGY: Panel = ("energy_kj", "total UAV energy per episode (kJ)")
REWARD: Panel = ("episode_reward", "evaluation episode reward")
#: Swept quantities that are a learner's hyperparameters (a reference, which has none, runs once).
HYPERPARAMETER_KEYS = ("learning_rate", "gamma")


def _ris_scenario(value: float, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    cols = int(env_kwargs.get("ris_cols", star_ris_uvaa.ScenarioConfig().ris_cols))
    if value != int(value) or int(value) % cols:
        raise ValueError(f"N_S = {value:g} is not a multiple of ris_cols = {cols}")
    return {"ris_rows": int(value) // cols, "ris_cols": cols}


@dataclass(frozen=True)
class Experiment:
    """One experiment: its configurations, defaults and how to read the swept value back.

    :param name: registry key and results folder.
    :param figure: the paper's figure.
    :param key: swept quantity (``learning_rate``, ``gamma``, ``n_uavs``, ``ris_elements``) or None.
    :param symbol: short name of the swept quantity in labels (``lr``, ``N_M``, ...).
    :param values: default swept values; ``quick_values`` those of ``--quick``.
    :param algos: default algorithms (or the labels of ``variants``).
    :param env_kwargs: scenario fields fixed by the experiment (the ``*_blocked`` variants).
    :param variants: label -> (algorithm, scenario overrides, hyperparameter overrides), for experiments
        whose configurations are named variants rather than a swept value (``ablation``, ``learning_ab``).
    :param preset: ``default`` or ``paper`` (:mod:`experiments.presets`): the scenario and, per learner, the
        zoo-config values every configuration starts from (the experiment's own fields and the command's
        ``--env`` / ``--param`` override them).
    :param summary: what its figure shows (the help of its ``python -m experiments figure`` subcommand).
    :param kind: what its figure draws (:data:`KINDS`).
    :param panels: the metrics of a :data:`BARS` figure, one panel each.
    :param xlabel: the x axis of a :data:`BARS` figure.
    :param timesteps: default training slots per learner (``--timesteps``).
    :param seeds: default training seeds (``--seeds``; ``python -m experiments figure --quick``: the first).
    """

    name: str
    figure: str
    key: str | None = None
    symbol: str = ""
    values: tuple[float, ...] = ()
    quick_values: tuple[float, ...] = ()
    algos: tuple[str, ...] = SWEEP_ALGOS
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    variants: Mapping[str, Variant] = field(default_factory=dict)
    preset: str = "default"
    summary: str = ""
    kind: str = BARS
    panels: tuple[Panel, ...] = (REWARD, RATE, ENERGY)
    xlabel: str = "variant"
    timesteps: int = 6000
    seeds: tuple[int, ...] = (0, 1, 2)

    def __post_init__(self) -> None:
        check_preset(self.preset)
        if self.kind not in KINDS:
            raise ValueError(f"Experiment.kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def reported(self) -> bool:
        """Whether docs/results.md has a section for it (a :data:`TRAJECTORY` is one episode, not a statistic)."""
        return self.kind != TRAJECTORY

    @property
    def scenario(self) -> dict[str, Any]:
        """The scenario overrides every configuration starts from: the preset's, then the experiment's own."""
        return {**preset_scenario(self.preset), **self.env_kwargs}

    def configurations(
        self, values: Sequence[float], algos: Sequence[str], env_kwargs: Mapping[str, Any]
    ) -> list[tuple[str, str, dict[str, Any], dict[str, Any], float | None]]:
        """``(label, algo, env overrides, hyperparameter overrides, value)`` of every configuration."""
        env = {**preset_scenario(self.preset), **env_kwargs, **self.env_kwargs}  # the command's --env between
        if self.variants:
            unknown = sorted(set(algos) - self.variants.keys())
            if unknown:
                raise ValueError(f"{self.name} variants are {list(self.variants)}, not {unknown}")
            rows_of_variants: list[tuple[str, str, dict[str, Any], dict[str, Any], float | None]] = []
            for label in algos:
                algo, variant_env, variant_params = self.variants[label]
                rows_of_variants.append((label, algo, {**env, **variant_env}, dict(variant_params), None))
            return rows_of_variants
        if self.key is None:
            return [(algo, algo, env, {}, None) for algo in algos]
        rows: list[tuple[str, str, dict[str, Any], dict[str, Any], float | None]] = []
        for algo in algos:
            if algo in UNTRAINED and self.key in HYPERPARAMETER_KEYS:
                rows.append((algo, algo, dict(env), {}, None))  # no such hyperparameter: one configuration
                continue
            for value in values:
                params: dict[str, Any] = {}
                scenario = dict(env)
                if self.key in HYPERPARAMETER_KEYS:
                    params[self.key] = float(value)
                elif self.key == "n_uavs":
                    if value != int(value) or value < 1:
                        raise ValueError(f"N_M = {value:g} must be a positive integer")
                    scenario["n_uavs"] = int(value)
                else:
                    scenario.update(_ris_scenario(value, env))
                rows.append((f"{algo}_{self.symbol}={value:g}", algo, scenario, params, float(value)))
        return rows

    def declared_hyperparams(self, label: str, algo: str, value: float | None = None) -> dict[str, Any]:
        """The hyperparameter overrides the experiment itself gives configuration ``label`` (of ``algo``, at the
        swept ``value``): the preset's, then the configuration's own; a command's ``--param`` goes between."""
        token = label if self.variants else algo
        rows = self.configurations([value] if value is not None else [], [token], {})
        (extra,) = (row[3] for row in rows if row[0] == label)
        return {**preset_hyperparams(self.preset, algo), **extra}

    def specs(
        self,
        seeds: Sequence[int],
        timesteps: int | None,
        *,
        values: Sequence[float] | None = None,
        algos: Sequence[str] | None = None,
        env_kwargs: Mapping[str, Any] | None = None,
        params: Mapping[str, Any] | None = None,
        eval_episodes: int = 10,
        eval_every: int | None = None,
        eval_seed_start: int = EVAL_SEED_BASE,
    ) -> list[TrialSpec]:
        """The trials: every configuration x every seed (untrained policies get ``timesteps = 0``).

        :param timesteps: training slots per learner; None: each learner's ``n_timesteps`` of its zoo config
            (the paper's budget, :func:`experiments.zoo_config.paper_timesteps`).
        :param eval_every: slots between learning-curve evaluations; None: a tenth of the budget (a
            multiple of the episode length), 0: none.
        :param eval_seed_start: first env seed of the evaluation episodes (:class:`TrialSpec`).
        """
        rows = self.configurations(list(values or self.values), list(algos or self.algos), env_kwargs or {})
        specs = []
        for label, algo, scenario, extra, _ in rows:
            trained = algo not in UNTRAINED
            budget = (timesteps if timesteps is not None else paper_timesteps(algo)) if trained else 0
            horizon = int(star_ris_uvaa.ScenarioConfig.from_kwargs(**scenario).horizon)
            every = eval_every if eval_every is not None else (budget // 10) // horizon * horizon
            for seed in seeds:
                specs.append(
                    TrialSpec(
                        algo,
                        int(seed),
                        budget,
                        dict(scenario),
                        {**preset_hyperparams(self.preset, algo), **(params or {}), **extra} if trained else {},
                        eval_episodes,
                        every if trained else 0,
                        label,
                        eval_seed_start,
                    )
                )
        return specs

    def value_of(self, spec: TrialSpec | Mapping[str, Any]) -> float | None:
        """The swept value of a spec (or of a result file's ``spec``), read from its overrides."""
        data = spec if isinstance(spec, Mapping) else vars(spec)
        if self.key in HYPERPARAMETER_KEYS:
            return float(data["hyperparams"][self.key]) if self.key in data["hyperparams"] else None
        if self.key is None:
            return None
        config = star_ris_uvaa.ScenarioConfig.from_kwargs(**data["env_kwargs"])
        return float(config.n_uavs if self.key == "n_uavs" else config.ris_rows * config.ris_cols)


#: The policies of the hyperparameter sweeps (Fig. 2(a)-(b)): HMCD at each value, the references once (the
#: convergence gate's yardsticks).
TUNING_ALGOS = ("hmcd", "random", "hover", "toward_ris", "best_scripted")
_CONVERGENCE: dict[str, Any] = {"figure": "Fig. 2(c)", "kind": CONVERGENCE}
_SUMMARY = "training episode reward of the learners, the references' evaluation rewards beside them"
_CPU_CURVES: dict[str, Any] = {"timesteps": 2000, "seeds": (0, 1)}
_CPU_BARS: dict[str, Any] = {"timesteps": 1200, "seeds": (0,)}
_LR: dict[str, Any] = {
    "key": "learning_rate",
    "symbol": "lr",
    "values": (7e-4, 3e-3, 1e-4),
    "quick_values": (7e-4, 3e-3),
}
_GAMMA: dict[str, Any] = {
    "key": "gamma",
    "symbol": "gamma",
    "values": (0.90, 0.99, 0.999),
    "quick_values": (0.9, 0.999),
}
_UAVS: dict[str, Any] = {
    "figure": "Figs. 3-4",
    "key": "n_uavs",
    "symbol": "N_M",
    "values": (4, 8, 12, 16),
    "quick_values": (2, 3),
    "panels": (RATE, ENERGY),
    "xlabel": "N_M (UAVs)",
}
_RIS: dict[str, Any] = {
    "figure": "Fig. 5",
    "key": "ris_elements",
    "symbol": "N_S",
    "values": (60, 70, 80, 90, 100),
    "quick_values": (6, 9),
    "panels": (RATE,),
    "xlabel": "N_S (STAR-RIS elements)",
}
_EXPERIMENTS = (
    Experiment("convergence", **_CONVERGENCE, summary=_SUMMARY, **_CPU_CURVES),
    Experiment("convergence_paper", **_CONVERGENCE, preset="paper"),
    Experiment("convergence_no_hold", **_CONVERGENCE, env_kwargs=SEPARATION_PENALTY),
    Experiment("convergence_penalty", **_CONVERGENCE, env_kwargs={**PENALTY, **SEPARATION_PENALTY}),
    Experiment("convergence_exact", **_CONVERGENCE, env_kwargs={"array_model": "exact"}),
    Experiment(
        "lr",
        "Fig. 2(a)",
        **_LR,
        algos=TUNING_ALGOS,
        kind=CURVES,
        summary="HMCD for several learning rates",
        **_CPU_CURVES,
    ),
    Experiment(
        "gamma",
        "Fig. 2(b)",
        **_GAMMA,
        algos=TUNING_ALGOS,
        kind=CURVES,
        summary="HMCD for several discount factors",
        **_CPU_CURVES,
    ),
    Experiment(
        "uav_count",
        **_UAVS,
        summary="average sum rate and total UAV energy per episode against the number of UAVs N_M",
        **_CPU_BARS,
    ),
    Experiment("ris_size", **_RIS, summary="average sum rate against the number of STAR-RIS elements N_S", **_CPU_BARS),
    Experiment("uav_count_blocked", **_UAVS, env_kwargs=BLOCKED),
    Experiment("ris_size_blocked", **_RIS, env_kwargs=BLOCKED),
    Experiment("ablation", "Sec. VI", algos=tuple(ABLATION), variants=ABLATION),
    Experiment("learning_ab", "learning study", algos=tuple(LEARNING_AB), variants=LEARNING_AB),
    Experiment("credit", "learning study", algos=tuple(CREDIT), variants=CREDIT, timesteps=20000),
    Experiment("residual", "learning study", algos=tuple(RESIDUAL), variants=RESIDUAL, timesteps=20000),
    Experiment(
        "residual_blocked",
        "learning study",
        algos=tuple(RESIDUAL),
        variants=RESIDUAL,
        timesteps=20000,
        env_kwargs=BLOCKED,
    ),
    Experiment(
        "residual_moves", "learning study", algos=tuple(RESIDUAL_MOVES), variants=RESIDUAL_MOVES, timesteps=20000
    ),
    Experiment(
        "residual_credit", "learning study", algos=tuple(RESIDUAL_CREDIT), variants=RESIDUAL_CREDIT, timesteps=20000
    ),
    Experiment(
        "residual_credit_excitation",
        "learning study",
        algos=tuple(RESIDUAL_CREDIT_EXCITATION),
        variants=RESIDUAL_CREDIT_EXCITATION,
        timesteps=20000,
    ),
    Experiment(
        "residual_credit_blocked",
        "learning study",
        algos=tuple(RESIDUAL_CREDIT),
        variants=RESIDUAL_CREDIT,
        timesteps=20000,
        env_kwargs=BLOCKED,
    ),
    Experiment(
        "residual_excitation",
        "learning study",
        algos=tuple(RESIDUAL_EXCITATION),
        variants=RESIDUAL_EXCITATION,
        timesteps=20000,
    ),
    Experiment("update_rate", "performance", algos=tuple(UPDATE_RATE), variants=UPDATE_RATE, timesteps=20000),
    Experiment(
        "trajectory",
        "Fig. 6",
        algos=("hmcd",),
        kind=TRAJECTORY,
        summary="3D and top-view UAV trajectories of one evaluation episode (and an HTML viewer)",
        timesteps=2000,
        seeds=(0,),
    ),
)
EXPERIMENTS: dict[str, Experiment] = {experiment.name: experiment for experiment in _EXPERIMENTS}
#: The experiments of Fig. 2(c): the convergence study on each way of holding the constraints.
CONVERGENCE_EXPERIMENTS = tuple(name for name, experiment in EXPERIMENTS.items() if experiment.kind == CONVERGENCE)
