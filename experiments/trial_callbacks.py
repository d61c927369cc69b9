"""The callbacks of a trial's training run and the per-episode numbers a result file keeps: the learning
curve's periodic evaluations (:class:`EvaluationCurveCallback`) and a budget that spans several ``learn``
calls (:class:`WholeBudgetProgress`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from experiments.evaluation import COLUMNS

#: The per-episode numbers of a result file's ``episodes`` (the evaluation table's columns and two counts).
EPISODE_KEYS = (*(key for key, _ in COLUMNS), "out_of_bounds", "collisions")


def episode_rows(episodes: Sequence[Mapping[str, Any]]) -> list[dict[str, float]]:
    """The per-episode numbers kept in a result file (seed and :data:`EPISODE_KEYS`, without the tracks)."""
    return [{"seed": int(e["seed"]), **{key: float(e[key]) for key in EPISODE_KEYS if key in e}} for e in episodes]


class EvaluationCurveCallback(BaseCallback):
    """Every ``every`` slots, evaluate the deterministic policy on fixed seeds and keep the means.

    :param evaluate_now: function of the model returning the evaluation episodes.
    :param every: slots between evaluations.
    """

    def __init__(
        self,
        evaluate_now: Callable[[Any], list[dict[str, Any]]],
        every: int,
        on_point: Callable[[dict[str, float]], None] | None = None,
    ) -> None:
        super().__init__()
        self.evaluate_now = evaluate_now
        self.every = every
        self.on_point = on_point
        self.points: list[dict[str, float]] = []

    def _on_step(self) -> bool:
        if self.every and self.num_timesteps % self.every == 0:
            rows = episode_rows(self.evaluate_now(self.model))
            means = {key: float(np.mean([row[key] for row in rows])) for key in EPISODE_KEYS}
            self.points.append({"timesteps": float(self.num_timesteps), **means})
            if self.on_point is not None:
                self.on_point(self.points[-1])
        return True


class WholeBudgetProgress(BaseCallback):
    """Make one of several consecutive ``learn`` calls count its progress against the whole budget.

    SB3's ``learn(n, reset_num_timesteps=False)`` sets ``_total_timesteps`` to the end of that call, which
    would change the progress that schedules and eq. 29's ``zeta`` read; at the start of each call this
    puts back the trial's budget, so a run in pieces computes what one ``learn(budget)`` computes.
    """

    def __init__(self, total_timesteps: int) -> None:
        super().__init__()
        self.total_timesteps = total_timesteps

    def _on_training_start(self) -> None:
        self.model._total_timesteps = self.total_timesteps

    def _on_step(self) -> bool:
        return True
