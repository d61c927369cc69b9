"""experiments.verdicts: the convergence gate and the rules that turn an effect's CIs into a verdict."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from experiments import verdicts


def run(curve: list[float], final: float, total: int = 10_000) -> dict[str, Any]:
    """One seed's result file, as far as the gate reads it: evaluations evenly spaced to ``total``."""
    steps = np.linspace(total / len(curve), total, len(curve))
    return {
        "curve": [{"timesteps": float(t), "episode_reward": float(v)} for t, v in zip(steps, curve)],
        "episodes": [{"seed": 100_000 + i, "episode_reward": final} for i in range(3)],
    }


def effect(low: float, high: float, t_low: float = math.nan, t_high: float = math.nan) -> dict[str, float]:
    return {"value": (low + high) / 2, "low": low, "high": high, "t_low": t_low, "t_high": t_high}


def test_a_flat_curve_above_the_reference_with_five_seeds_passes() -> None:
    """Each seed flat at its own level over the last 20 % (evaluations at 8,000-10,000 slots): the change
    of the mean curve (0) is within the last point's t half-width."""
    levels = [300.0, 310.0, 320.0, 330.0, 340.0]
    results = [run([100.0, 200.0, *[level] * 8], level) for level in levels]
    gate = verdicts.convergence_gate("hmcd", results, {"hover": 150.0, "toward_ris": 290.0})
    assert gate.change == pytest.approx(0.0)
    half = 2.7764451 * np.std(levels, ddof=1) / np.sqrt(5)  # t(0.975, 4) s / sqrt(n)
    assert gate.half_width == pytest.approx(half, rel=1e-6)
    assert (gate.reference, gate.reference_mean, gate.mean) == ("toward_ris", 290.0, 320.0)
    assert gate.passed and verdicts.gate_verdict([gate]) is None
    assert gate.describe() == f"hmcd n=5: plateau (change +0.0 <= {half:.1f}), above toward_ris (320.0 > 290.0)"


def test_a_climbing_curve_fails_the_plateau_and_says_so() -> None:
    results = [run(list(np.linspace(30.0, 300.0, 10) + i), 300.0 + i) for i in range(5)]
    gate = verdicts.convergence_gate("masac", results, {"toward_ris": 200.0})
    # evaluations at 8,000 and 10,000 slots: the mean rises by 2 x 30 = 60 over a spread of 1.6 seeds
    assert gate.change == pytest.approx(60.0) and not gate.plateau and gate.learned
    assert verdicts.gate_verdict([gate]) == verdicts.NOT_CONVERGED
    assert verdicts.failures(gate).startswith("still changing (+60.0 > ")


def test_below_the_strongest_reference_or_without_one_has_not_learned() -> None:
    results = [run([250.0] * 10, 250.0 + i) for i in range(5)]
    gate = verdicts.convergence_gate("sal", results, {"hover": 100.0, "toward_ris": 290.0})
    assert gate.plateau and not gate.learned
    assert gate.clearly_below  # with 5 seeds the gate cell needs no word on the interval
    assert verdicts.failures(gate) == "not above toward_ris (252.0 <= 290.0)"
    alone = verdicts.convergence_gate("sal", results, {})
    assert not alone.passed and verdicts.failures(alone) == "no scripted reference run"


def test_too_few_seeds_or_evaluations_cannot_pass() -> None:
    three = [run([300.0] * 10, 300.0 + i) for i in range(3)]
    gate = verdicts.convergence_gate("hmcd", three, {"toward_ris": 200.0})
    assert gate.plateau and gate.learned and not gate.passed
    assert verdicts.gate_verdict([gate]) == verdicts.TOO_FEW_SEEDS
    coarse = [run([300.0, 300.0 + i], 300.0 + i) for i in range(5)]  # one evaluation in the last 20 %
    gate = verdicts.convergence_gate("hmcd", coarse, {"toward_ris": 200.0})
    assert math.isnan(gate.change) and verdicts.failures(gate) == "curve too short to tell"
    random = verdicts.Gate("random", 5, trained=False)
    assert random.passed and random.describe() == "random n=5: untrained"
    assert verdicts.summary([gate, random]) == "1 of 2 pass; hmcd: curve too short to tell"


def test_the_decision_interval_is_the_union_of_bootstrap_and_t() -> None:
    assert verdicts.decision_interval(effect(0.1, 0.3, -0.05, 0.35)) == (-0.05, 0.35)
    assert verdicts.decision_interval(effect(0.1, 0.3)) == (0.1, 0.3)  # no t-interval: the bootstrap's


@pytest.mark.parametrize(
    ("interval", "direction", "size", "verdict"),
    [
        ((0.2, 0.6), 1, 0.393, verdicts.REPRODUCED),
        ((0.2, 0.6, -0.1, 0.7), 1, 0.393, verdicts.INCONCLUSIVE),  # the t-interval reaches zero
        ((0.01, 0.39346), 1, 0.393, verdicts.REPRODUCED),  # the claimed size inside, just
        ((0.01, 0.38), 1, 0.393, verdicts.CONTRADICTED),  # a gain, smaller than claimed
        ((-0.03, 0.04), 1, 1.25, verdicts.CONTRADICTED),  # +125 % claimed, about zero measured
        ((-0.3, 1.5), 1, 1.25, verdicts.INCONCLUSIVE),
        ((0.5, 2.0), 1, None, verdicts.REPRODUCED),
        ((-2.0, -0.5), 1, None, verdicts.CONTRADICTED),
        ((-2.0, 0.5), 1, None, verdicts.INCONCLUSIVE),
        ((-2.0, -0.5), -1, None, verdicts.REPRODUCED),
        ((0.0, 0.0), 1, None, verdicts.INCONCLUSIVE),  # exactly equal: neither
    ],
)
def test_effect_verdicts(interval: tuple[float, ...], direction: int, size: float | None, verdict: str) -> None:
    assert verdicts.effect_verdict(effect(*interval), direction, size) == verdict


def test_a_claim_of_several_effects() -> None:
    assert verdicts.combine([verdicts.REPRODUCED] * 3) == verdicts.REPRODUCED
    assert verdicts.combine([verdicts.REPRODUCED, verdicts.INCONCLUSIVE]) == verdicts.INCONCLUSIVE
    assert verdicts.combine([verdicts.INCONCLUSIVE, verdicts.CONTRADICTED]) == verdicts.CONTRADICTED
    assert verdicts.combine([]) == verdicts.INCONCLUSIVE


def test_three_seeds_clearly_below_the_reference_have_not_converged() -> None:
    """Seeds at 366, 372 and 378: the t-interval [351.1, 392.9] lies below best_scripted's 1075, so more seeds
    could not make the learner pass; the verdict is not converged, not too few seeds."""
    three = [run([level] * 10, level) for level in (366.0, 372.0, 378.0)]
    gate = verdicts.convergence_gate("hmcd", three, {"toward_ris": 269.0, "best_scripted": 1075.0})
    half = 4.3026527 * 6.0 / np.sqrt(3)  # t(0.975, 2) s / sqrt(n)
    assert gate.upper == pytest.approx(372.0 + half, rel=1e-6) and gate.clearly_below
    assert verdicts.gate_verdict([gate]) == verdicts.NOT_CONVERGED
    assert verdicts.failures(gate) == (
        f"n=3 < 5, not above best_scripted (372.0 <= 1075.0), t-interval below it (upper bound {372.0 + half:.1f})"
    )
    # the same seeds against a reference inside their interval: more seeds could tell, so too few seeds
    close = verdicts.convergence_gate("hmcd", three, {"toward_ris": 380.0})
    assert not close.learned and not close.clearly_below
    assert verdicts.gate_verdict([close]) == verdicts.TOO_FEW_SEEDS
    # Random is untrained: its gate never fails on learning
    assert not verdicts.Gate("random", 3, trained=False, upper=100.0, reference_mean=1075.0).clearly_below
