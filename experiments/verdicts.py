"""The verdict rules of the claims table: a convergence gate, enough seeds, and CIs that decide.

A claim about trained policies is judged only from configurations that pass the **gate**
(:func:`convergence_gate`), each with at least :data:`experiments.stats.MIN_SEEDS` training seeds:

1. *plateau*: over the last :data:`PLATEAU_FRACTION` of the run, the mean evaluation curve over seeds (the
   periodic deterministic evaluations, ``curve`` of the result files) changes by less than the half-width
   of the 95 % t-interval of its last point: ``|m(T) - m(t_0)| <= h(T)``, with ``t_0`` the first evaluation
   at or after ``0.8 T``;
2. *learned*: the mean over seeds of the final evaluation reward is above the mean of the strongest
   scripted reference (the best of :data:`REFERENCES` run in the same experiment at the same swept value).

A configuration that fails either gets the claim's verdict ``not converged at this budget``; one with too
few seeds gets ``too few seeds``, unless it fails *learned* at 95 % confidence (the upper bound of the 95 %
t-interval of its seeds' final rewards is below the reference: more seeds would not lift it over), which is
``not converged at this budget`` at any number of seeds. Random, untrained, needs the seeds alone (its seed
is its action seed). Neither verdict says anything about the claim. Past the gate, an effect is judged on the **decision
interval**, the union of its bootstrap CI and its t-interval (the more cautious of the two at every bound,
:func:`decision_interval`):

- ``reproduced``: it excludes zero in the claimed direction and, for a claimed size, contains that size;
- ``contradicted``: it excludes the claimed size (a claimed direction alone: it lies wholly on the other
  side of zero);
- ``inconclusive``: neither (more seeds could go either way).

A claim that holds for any policy (the UAVs' energy grows with N_M) may be judged from the scripted
references alone, whose only randomness is the episode; its row says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from experiments import stats

REPRODUCED = "reproduced"
CONTRADICTED = "contradicted"
INCONCLUSIVE = "inconclusive"
NOT_CONVERGED = "not converged at this budget"
TOO_FEW_SEEDS = "too few seeds"
NOT_RUN = "not run"
#: Every verdict, in the order the report counts them.
VERDICTS = (REPRODUCED, CONTRADICTED, INCONCLUSIVE, NOT_CONVERGED, TOO_FEW_SEEDS, NOT_RUN)
#: The scripted references a learner must pass (the strongest one run in the same experiment counts).
REFERENCES = ("hover", "toward_ris", "best_scripted")
#: The trailing share of the run over which the evaluation curve must have flattened.
PLATEAU_FRACTION = 0.2


@dataclass(frozen=True)
class Gate:
    """The convergence gate of one trained configuration (see the module docstring).

    :ivar label: the configuration.
    :ivar seeds: its training seeds.
    :ivar change: ``m(T) - m(t_0)``, the mean curve's change over the last :data:`PLATEAU_FRACTION`.
    :ivar half_width: ``h(T)``, the half-width of the 95 % t-interval of the curve's last point.
    :ivar mean: mean over seeds of the final evaluation reward.
    :ivar reference: the strongest scripted reference's name ('' when none was run).
    :ivar reference_mean: its mean final evaluation reward (NaN when none was run).
    :ivar trained: False for a policy that does not learn (Random): only its seeds are checked.
    :ivar upper: upper bound of the 95 % t-interval of the seeds' final evaluation rewards (NaN below 2 seeds).
    """

    label: str
    seeds: int
    change: float = math.nan
    half_width: float = math.nan
    mean: float = math.nan
    reference: str = ""
    reference_mean: float = math.nan
    trained: bool = True
    upper: float = math.nan

    @property
    def plateau(self) -> bool:
        return not self.trained or bool(abs(self.change) <= self.half_width)

    @property
    def learned(self) -> bool:
        return not self.trained or bool(self.mean > self.reference_mean)

    @property
    def clearly_below(self) -> bool:
        """Not *learned* at any number of seeds: the t-interval's upper bound is below the reference."""
        return self.trained and bool(self.upper < self.reference_mean)

    @property
    def enough_seeds(self) -> bool:
        return self.seeds >= stats.MIN_SEEDS

    @property
    def passed(self) -> bool:
        return self.enough_seeds and self.plateau and self.learned

    def describe(self) -> str:
        """``hmcd n=3: plateau (change +1.2 <= 14.3), above toward_ris (404.7 > 293.9)`` and the like."""
        if not self.trained:
            return f"{self.label} n={self.seeds}: untrained"
        plateau = "plateau" if self.plateau else "still changing"
        sign = "<=" if self.plateau else ">"
        if not self.reference:
            learned = "no scripted reference run"
        else:
            relation = ">" if self.learned else "<="
            word = "above" if self.learned else "not above"
            learned = f"{word} {self.reference} ({self.mean:.1f} {relation} {self.reference_mean:.1f})"
        return (
            f"{self.label} n={self.seeds}: {plateau} (change {self.change:+.1f} {sign} {self.half_width:.1f}), "
            f"{learned}"
        )


def _mean_curve(results: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Evaluation timesteps every seed has, and the ``(seeds, points)`` rewards there."""
    curves = [{float(p["timesteps"]): float(p["episode_reward"]) for p in r.get("curve") or []} for r in results]
    common = sorted(set.intersection(*(set(c) for c in curves))) if curves else []
    return np.array(common), np.array([[c[t] for t in common] for c in curves]).reshape(len(curves), len(common))


def plateau_change(results: Sequence[Mapping[str, Any]]) -> tuple[float, float]:
    """``(m(T) - m(t_0), h(T))`` of the gate's plateau test; ``(nan, nan)`` when the curve cannot tell
    (fewer than two evaluations in the last :data:`PLATEAU_FRACTION`, or fewer than two seeds)."""
    timesteps, rewards = _mean_curve(results)
    if timesteps.size == 0 or rewards.shape[0] < 2:
        return math.nan, math.nan
    window = np.flatnonzero(timesteps >= (1.0 - PLATEAU_FRACTION) * timesteps[-1])
    if window.size < 2:
        return math.nan, math.nan
    low, high = stats.t_interval(rewards[:, -1])
    mean = rewards.mean(axis=0)
    return float(mean[-1] - mean[window[0]]), float((high - low) / 2)


def convergence_gate(label: str, results: Sequence[Mapping[str, Any]], references: Mapping[str, float]) -> Gate:
    """The gate of one trained configuration.

    :param label: the configuration's label.
    :param results: its result files, one per seed.
    :param references: scripted reference name -> its mean final evaluation reward, from the same
        experiment and swept value (the strongest one counts; empty: the gate fails as *not learned*).
    """
    change, half_width = plateau_change(results)
    reward = stats.units(results, "episode_reward")
    name = max(references, key=lambda n: references[n]) if references else ""
    return Gate(
        label=label,
        seeds=len(results),
        change=change,
        half_width=half_width,
        mean=float(reward.mean()) if reward.size else math.nan,
        reference=name,
        reference_mean=references[name] if name else math.nan,
        upper=stats.t_interval(reward)[1],
    )


def failures(gate: Gate) -> str:
    """Why a gate is not passed, in a few words ('' when it is)."""
    reasons = []
    if not gate.enough_seeds:
        reasons.append(f"n={gate.seeds} < {stats.MIN_SEEDS}")
    if not gate.plateau:
        reasons.append(
            "curve too short to tell"
            if math.isnan(gate.change)
            else f"still changing ({gate.change:+.1f} > {gate.half_width:.1f})"
        )
    if not gate.learned:
        reasons.append(
            "no scripted reference run"
            if not gate.reference
            else f"not above {gate.reference} ({gate.mean:.1f} <= {gate.reference_mean:.1f})"
        )
        if gate.clearly_below and not gate.enough_seeds:  # why the verdict is not "too few seeds"
            reasons[-1] += f", t-interval below it (upper bound {gate.upper:.1f})"
    return ", ".join(reasons)


def summary(gates: Sequence[Gate]) -> str:
    """``2 of 4 pass; sal: still changing (+15.7 > 7.2); maddpg: n=3 < 5`` (the claims table's gate cell)."""
    if not gates:
        return "no learner or seeded policy"
    failed = [(gate.label, failures(gate)) for gate in gates if not gate.passed]
    text = f"{len(gates) - len(failed)} of {len(gates)} pass"
    return text + "".join(f"; {label}: {why}" for label, why in failed)


def gate_verdict(gates: Sequence[Gate]) -> str | None:
    """``too few seeds`` or ``not converged at this budget`` when any gate is not passed, else None; a gate
    clearly below its reference makes it ``not converged at this budget`` whatever the seeds."""
    if any(gate.clearly_below for gate in gates):
        return NOT_CONVERGED
    if any(not gate.enough_seeds for gate in gates):
        return TOO_FEW_SEEDS
    if any(not gate.passed for gate in gates):
        return NOT_CONVERGED
    return None


def decision_interval(effect: Mapping[str, float]) -> tuple[float, float]:
    """The union of an effect's bootstrap CI (``low``, ``high``) and t-interval (``t_low``, ``t_high``);
    a NaN t-interval (fewer than two units) leaves the bootstrap CI."""
    lows = [v for v in (effect["low"], effect.get("t_low", math.nan)) if not math.isnan(v)]
    highs = [v for v in (effect["high"], effect.get("t_high", math.nan)) if not math.isnan(v)]
    return min(lows), max(highs)


def effect_verdict(effect: Mapping[str, float], direction: int = 1, size: float | None = None) -> str:
    """The verdict of one effect (module docstring).

    :param effect: :func:`experiments.stats.difference_interval`'s dict.
    :param direction: +1 if the claim says the effect is positive, -1 if negative.
    :param size: the claimed size (same units as ``effect``), or None for a direction alone.
    """
    low, high = decision_interval(effect)
    tolerance = 1e-9 * max(1.0, abs(low), abs(high))  # float rounding of exact data
    excludes_zero = low > 0 if direction > 0 else high < 0
    if size is None:
        wrong_side = high < 0 if direction > 0 else low > 0
        return REPRODUCED if excludes_zero else CONTRADICTED if wrong_side else INCONCLUSIVE
    inside = low - tolerance <= size <= high + tolerance
    if excludes_zero and inside:
        return REPRODUCED
    return INCONCLUSIVE if inside else CONTRADICTED


def combine(verdicts: Sequence[str]) -> str:
    """The verdict of a claim made of several effects (every step of an ordering, every algorithm): all
    reproduced -> reproduced; any contradicted -> contradicted; else inconclusive."""
    if verdicts and all(v == REPRODUCED for v in verdicts):
        return REPRODUCED
    return CONTRADICTED if CONTRADICTED in verdicts else INCONCLUSIVE
