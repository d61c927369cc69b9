"""The claims of Sec. VI-B (Fig. 2(a)-(b)) and the ablation's, checked against result files.

- **Fig. 2(a)**, learning rates 7e-4, 3e-3, 1e-4: a higher rate converges faster, a lower one more slowly,
  and 7e-4 ends best of the three (the higher rate "may fall into a local optimum").
- **Fig. 2(b)**, discount factors 0.90, 0.99, 0.999: 0.999 converges faster at first and fluctuates more late
  in training than 0.90.
- **Ablation** (the conclusion's "further strengthened by self-attention evaluation and an adaptive velocity
  transition mechanism", and Fig. 4's "precision energy allocation via the self-attention evaluation and
  reduced ineffective movements through the adaptive velocity transition"): each of the two raises HMCD's
  reward and lowers its energy; ATSO raises the sum rate over a fixed STAR-RIS.

"At first" is the mean training-episode reward over the first :data:`EARLY_FRACTION` of the run; the late
fluctuation is the standard deviation of the training-episode rewards over its last :data:`LATE_FRACTION`,
per seed. Every comparison is over training seeds (Welch), judged by :mod:`experiments.verdicts` after the
convergence gate, as in :mod:`experiments.claims`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from experiments.claims import ClaimRow, Config, _budget, _ci, _gate_text, _judged, gates, ordering
from experiments.verdicts import NOT_RUN

#: The share of a run whose training episodes measure how fast it converges "at first".
EARLY_FRACTION = 0.25
#: The share of a run at its end whose training episodes measure its late fluctuation.
LATE_FRACTION = 0.25


def _episode_rewards(result: Mapping[str, Any]) -> np.ndarray:
    return np.array([float(row["episode_reward"]) for row in result.get("history") or []])


def early_speed(config: Config) -> np.ndarray:
    """Per seed with a training history, its mean training-episode reward over the first
    :data:`EARLY_FRACTION` of its episodes."""
    rewards = [_episode_rewards(r) for r in config.results]
    return np.array([r[: max(1, int(EARLY_FRACTION * r.size))].mean() for r in rewards if r.size])


def late_fluctuation(config: Config) -> np.ndarray:
    """Per seed with at least two late training episodes, the standard deviation of its training-episode
    rewards over the last :data:`LATE_FRACTION` of its episodes."""
    rewards = [_episode_rewards(r) for r in config.results]
    late = [r[-max(2, int(LATE_FRACTION * r.size)) :] for r in rewards if r.size >= 2]
    return np.array([np.std(r, ddof=1) for r in late])


def _final(metric: str) -> Callable[[Config], np.ndarray]:
    return lambda config: config.scores(metric)


def _compare(
    claim: str,
    scenario: str,
    configs: Sequence[Config],
    first: Config | None,
    second: Config | None,
    measure: Callable[[Config], np.ndarray],
    what: str,
    higher: bool = True,
) -> ClaimRow:
    """The claim that ``first`` is above (``higher``) or below ``second`` in ``measure``, per seed."""
    if first is None or second is None:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    a, b = measure(first), measure(second)
    if a.size < 2 or b.size < 2:
        return ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)
    effect, _, steps = ordering([(first.label, a), (second.label, b)], higher)
    gated = gates(configs, [first, second])
    difference = f"{first.label} - {second.label}" if higher else f"{second.label} - {first.label}"
    text = f"{what}: {first.label} {np.mean(a):.2f}, {second.label} {np.mean(b):.2f}; {difference} {_ci(steps[0])}"
    return ClaimRow(claim, scenario, text, _budget([first, second]), _gate_text(gated), _judged([effect], gated))


def _at(configs: Sequence[Config], value: float) -> Config | None:
    return next((c for c in configs if c.trained and c.value is not None and np.isclose(c.value, value)), None)


def _label(configs: Sequence[Config], label: str) -> Config | None:
    return next((c for c in configs if c.label == label), None)


def lr_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """Fig. 2(a): the learning rate's effect on HMCD's convergence and final reward."""
    base, high, low = _at(configs, 7e-4), _at(configs, 3e-3), _at(configs, 1e-4)
    speed = Config.speed
    rows = [
        _compare(
            "A higher learning rate converges faster (3e-3 above 7e-4, area under the training curve)",
            scenario,
            configs,
            high,
            base,
            speed,
            "mean training reward",
        ),
        _compare(
            "A lower learning rate converges more slowly (1e-4 below 7e-4, area under the training curve)",
            scenario,
            configs,
            low,
            base,
            speed,
            "mean training reward",
            higher=False,
        ),
    ]
    claim = "Learning rate 7e-4 ends highest of 7e-4, 3e-3, 1e-4 (final reward)"
    others = [c for c in (high, low) if c is not None]
    if base is None or not others:
        return [*rows, ClaimRow(claim, scenario, "-", "-", "-", NOT_RUN)]
    rival = max(others, key=lambda c: float(np.mean(c.scores("episode_reward"))))
    rows.append(_compare(claim, scenario, configs, base, rival, _final("episode_reward"), "final reward"))
    return rows


def gamma_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """Fig. 2(b): the discount factor's effect on HMCD's early convergence and late fluctuation."""
    high, base = _at(configs, 0.999), _at(configs, 0.90)
    early = f"mean training reward over the first {EARLY_FRACTION:.0%}"
    late = f"std of training-episode rewards over the last {LATE_FRACTION:.0%}"
    return [
        _compare("gamma 0.999 converges faster at first than 0.90", scenario, configs, high, base, early_speed, early),
        _compare(
            "gamma 0.999 fluctuates more late in training than 0.90",
            scenario,
            configs,
            high,
            base,
            late_fluctuation,
            late,
        ),
    ]


def ablation_claims(configs: Sequence[Config], scenario: str) -> list[ClaimRow]:
    """Each of HMCD's two improvements raises its reward and lowers its energy; ATSO raises the sum rate over a
    fixed STAR-RIS."""
    hmcd = _label(configs, "hmcd")
    rows = []
    for variant, part in (("hmcd_no_attention", "The self-attention critic"), ("hmcd_no_velocity", "Eq. 29")):
        other = _label(configs, variant)
        rows.append(
            _compare(
                f"{part} raises HMCD's reward (HMCD vs {variant})",
                scenario,
                configs,
                hmcd,
                other,
                _final("episode_reward"),
                "final reward",
            )
        )
        rows.append(
            _compare(
                f"{part} lowers HMCD's energy (HMCD vs {variant})",
                scenario,
                configs,
                hmcd,
                other,
                _final("energy_kj"),
                "energy kJ",
                higher=False,
            )
        )
    fixed = _label(configs, "hmcd_ris_fixed")
    rows.append(
        _compare(
            "ATSO raises the sum rate over a fixed STAR-RIS (HMCD with each)",
            scenario,
            configs,
            hmcd,
            fixed,
            _final("rate_mbps"),
            "sum rate Mbit/s",
        )
    )
    return rows
