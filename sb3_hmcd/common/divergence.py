"""A check that the critics' Q-values stay within the range any return can have.

A discounted soft return is bounded: with ``|r^m| <= R_m`` and ``|alpha_m log pi_m| <= H_m`` on every slot,
``|Q_m| <= (R_m + H_m) / (1 - gamma)``. A critic whose values leave that range by a wide margin has
diverged (its targets feed on its own extrapolation), and the policy trained on it follows. The learners
log ``train/q_bound_ratio``, the largest ``|mean Q_m| (1 - gamma) / (R_m + H_m)`` over the agents, with
``R_m`` and ``H_m`` the largest values seen in the sampled minibatches so far, and warn once when it
passes :data:`DIVERGENCE_RATIO`. A healthy run stays below 1.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["DIVERGENCE_RATIO", "DivergenceMonitor"]

#: ``train/q_bound_ratio`` above which a critic counts as diverged (the bound itself is 1; the margin
#: leaves room for a critic's ordinary approximation error).
DIVERGENCE_RATIO = 3.0


class DivergenceMonitor:
    """
    Tracks the per-agent reward and entropy-bonus bounds and compares the critics' mean Q-values with them.

    :param gamma: The discount factor; with ``gamma = 1`` no bound exists and the ratio is 0.
    :param threshold: The ratio above which :meth:`update` warns (once per monitor).
    """

    def __init__(self, gamma: float, threshold: float = DIVERGENCE_RATIO) -> None:
        self.gamma = float(gamma)
        self.threshold = float(threshold)
        self.bound: np.ndarray | None = None
        self.warned = False

    def update(self, reward_abs_max: np.ndarray, bonus_abs_max: np.ndarray | None, q_mean: np.ndarray) -> np.ndarray:
        """
        Fold one training call's largest per-agent ``|r^m|`` and ``|alpha_m log pi_m|`` into the bounds and
        return each agent's ratio ``|mean Q_m| (1 - gamma) / (R_m + H_m)``.

        :param reward_abs_max: ``max |r^m|`` over the call's minibatches (rewards as the critics see them,
            after ``reward_scale``), shape ``(N,)``.
        :param bonus_abs_max: ``max |alpha_m log pi_m(a'_m | s')|`` of the targets, shape ``(N,)``, or None
            for deterministic actors (no entropy terms).
        :param q_mean: The mean of each agent's first critic over the call's minibatches, shape ``(N,)``.
        :return: The ratios, shape ``(N,)``.
        """
        per_slot = np.asarray(reward_abs_max, dtype=float)
        if bonus_abs_max is not None:
            per_slot = per_slot + np.asarray(bonus_abs_max, dtype=float)
        self.bound = per_slot if self.bound is None else np.maximum(self.bound, per_slot)
        ratio = np.abs(np.asarray(q_mean, dtype=float)) * (1.0 - self.gamma) / np.maximum(self.bound, 1e-12)
        if not self.warned and (ratio > self.threshold).any():
            self.warned = True
            agents = [int(m) for m in np.flatnonzero(ratio > self.threshold)]
            warnings.warn(
                f"the critics of agent(s) {agents} have diverged: their mean Q-values are up to "
                f"{ratio.max():.1f}x the largest discounted return the rewards allow "
                f"(max |r| + max |alpha log pi| per slot, over 1 - gamma); see train/q_value and "
                "train/q_bound_ratio",
                RuntimeWarning,
                stacklevel=3,
            )
        return ratio
