"""A check that the critics' Q-values stay within the range any return can have.

A discounted soft return is bounded: with ``|r^m| <= R_m`` and ``|alpha_m log pi_m| <= H_m`` on every slot,
``|Q_m| <= (R_m + H_m) / (1 - gamma)``. A critic whose values leave that range by a wide margin has
diverged (its targets feed on its own extrapolation), and the policy trained on it follows. The learners
log ``train/q_bound_ratio``, the largest ``|mean Q_m| (1 - gamma) / (R_m + H_m)`` over the agents, with
``R_m`` and ``H_m`` the largest values seen in the sampled minibatches so far, and warn once when it
passes :data:`DIVERGENCE_RATIO`. A healthy run stays below 1.

The learners keep those maxima as each agent's signed range of the sampled rewards and bonuses
(:func:`widen_return_range`, saved with the model). The same range can also stop the feedback before it
starts: with ``clip_target_q`` the soft targets of eq. 23 are clamped into the range of discounted returns
it allows (:func:`clamp_to_return_range`).
A target outside that range comes from the critic's extrapolation alone: every return that the sampled
transitions can make lies inside it.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch as th

__all__ = [
    "DIVERGENCE_RATIO",
    "DivergenceMonitor",
    "clamp_to_return_range",
    "empty_return_range",
    "widen_return_range",
]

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


def empty_return_range(n_agents: int, device: th.device | str = "cpu") -> th.Tensor:
    """
    The range of no sample yet: rows ``(min r^m, max r^m, max |alpha_m log pi_m|)``, shape ``(3, N)``,
    at ``(+inf, -inf, 0)``.
    """
    return th.tensor([[np.inf], [-np.inf], [0.0]], device=device).repeat(1, n_agents)


def widen_return_range(return_range: th.Tensor, rewards: th.Tensor, bonus: th.Tensor | None) -> None:
    """
    Widen ``return_range`` (shape ``(3, N)``, see :func:`empty_return_range`) in place to hold a minibatch.

    :param rewards: The minibatch's rewards as the critics see them (after ``reward_scale``), shape ``(B, N)``.
    :param bonus: ``alpha_m log pi_m(a'_m | s')`` of the minibatch's targets, shape ``(B, N)``, or None for
        deterministic actors.
    """
    th.minimum(return_range[0], rewards.amin(dim=0), out=return_range[0])
    th.maximum(return_range[1], rewards.amax(dim=0), out=return_range[1])
    if bonus is not None:
        th.maximum(return_range[2], bonus.abs().amax(dim=0), out=return_range[2])


def clamp_to_return_range(target_q: th.Tensor, return_range: th.Tensor, gamma: float) -> th.Tensor:
    """
    Clamp soft targets into the range of every discounted soft return of one or more slots whose rewards and
    bonuses lie in ``return_range``, per agent: with ``lo = min r - H`` and ``hi = max r + H`` (``H`` the
    largest ``|alpha log pi|``), from ``min(lo, lo / (1 - gamma))`` to ``max(hi, hi / (1 - gamma))`` (an
    episode may end after one slot, so a positive ``lo`` bounds the returns by itself).

    :param target_q: The targets ``y_m`` of eq. 23, shape ``(B, N)``.
    :param return_range: Rows ``(min r, max r, max |alpha log pi|)``, shape ``(3, N)``, widened by this
        minibatch already (:func:`widen_return_range`).
    :param gamma: The discount factor, in ``[0, 1)``.
    :return: The clamped targets, shape ``(B, N)``.
    """
    horizon = 1.0 / (1.0 - gamma)
    lowest, highest = return_range[0] - return_range[2], return_range[1] + return_range[2]
    low = th.minimum(lowest, lowest * horizon)
    high = th.maximum(highest, highest * horizon)
    return th.clamp(target_q, min=low, max=high)
