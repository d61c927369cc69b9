"""HMCD's attention critic's autograd functions with hand-written backward passes (paper eqs. 27-28).

Like the layers' functions in :mod:`sb3_hmcd.common.autograd_ops`, each computes what a few plain torch
operations would, with fewer passes or fewer operations in its backward pass, runs its plain definition
under ``torch.compile`` and runs in autocast's dtype under ``torch.autocast``
(:func:`~sb3_hmcd.common.autograd_ops.in_autocast_dtype`); ``tests/test_algo_fused_ops.py`` checks each
against the plain definition with ``gradcheck``.
"""

from __future__ import annotations

from typing import Any

import torch as th

from sb3_hmcd.common.autograd_ops import autocast_dtype, in_autocast_dtype, mask_by_relu_

__all__ = ["masked_attention_mix", "shared_input_products"]


class _SharedInputProducts(th.autograd.Function):
    @staticmethod
    def forward(
        ctx: Any, hidden: th.Tensor, weight: th.Tensor, side_weight: th.Tensor, relu_input: bool
    ) -> tuple[th.Tensor, ...]:
        ctx.set_materialize_grads(False)
        if relu_input:
            hidden.relu_()
            ctx.mark_dirty(hidden)
        ctx.relu_input = relu_input
        ctx.save_for_backward(hidden, weight, side_weight)
        stacked = hidden.reshape(side_weight.shape[0], -1, hidden.shape[2])
        product, side_product = th.bmm(hidden, weight), th.bmm(stacked, side_weight)
        return (product, side_product, hidden) if relu_input else (product, side_product)

    @staticmethod
    def backward(
        ctx: Any, grad: th.Tensor | None, side_grad: th.Tensor | None, grad_relu: th.Tensor | None = None
    ) -> tuple[th.Tensor | None, ...]:
        hidden, weight, side_weight = ctx.saved_tensors
        stacked = hidden.reshape(side_weight.shape[0], -1, hidden.shape[2])
        grad_hidden = grad_weight = grad_side = None
        if ctx.needs_input_grad[0]:
            grad_hidden = th.bmm(grad, weight.transpose(1, 2)) if grad is not None else th.zeros_like(hidden)
            if side_grad is not None:
                grad_hidden.view_as(stacked).baddbmm_(side_grad, side_weight.transpose(1, 2))
            if ctx.relu_input:
                if grad_relu is not None:
                    grad_hidden.add_(grad_relu)
                mask_by_relu_(grad_hidden, hidden)
        if ctx.needs_input_grad[1] and grad is not None:
            grad_weight = th.bmm(hidden.transpose(1, 2), grad)
        if ctx.needs_input_grad[2] and side_grad is not None:
            grad_side = th.bmm(stacked.transpose(1, 2), side_grad)
        return grad_hidden, grad_weight, grad_side, None


def shared_input_products(
    hidden: th.Tensor, weight: th.Tensor, side_weight: th.Tensor, relu_input: bool = False
) -> tuple[th.Tensor, th.Tensor]:
    """
    ``hidden_k W_k`` per member and ``hidden S_c`` per group of members, from one input.

    Autograd would form the input gradient of each product separately and add them; here the narrow
    second one is accumulated in place into the first (and, with ``relu_input``, the ReLU mask is
    applied to that gradient in place as in :func:`relu_linear`).

    :param hidden: Inputs, shape ``(K, B, H)``; ``K = C * M`` members in ``C`` groups of ``M``.
    :param weight: Per-member weights, shape ``(K, H, F)``.
    :param side_weight: Per-group weights, shape ``(C, H, D)``.
    :param relu_input: Apply ReLU to ``hidden`` first, in place (``hidden`` holds pre-activations).
    :return: ``(K, B, F)`` and ``(C, M * B, D)`` (group ``c``'s members stacked along the rows).
    """
    if th.compiler.is_compiling():
        if relu_input:
            hidden = th.relu(hidden)
        return th.bmm(hidden, weight), th.bmm(hidden.reshape(side_weight.shape[0], -1, hidden.shape[2]), side_weight)
    dtype = autocast_dtype(hidden)
    if dtype is not None:
        outputs = in_autocast_dtype(_SharedInputProducts, dtype, (hidden, weight, side_weight), relu_input)
    else:
        outputs = _SharedInputProducts.apply(hidden, weight, side_weight, relu_input)
    return outputs[0], outputs[1]


class _MaskedAttentionMix(th.autograd.Function):
    @staticmethod
    def forward(ctx: Any, queries: th.Tensor, actions: th.Tensor, mask: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        n_groups, n_agents_batch, dim = queries.shape
        batch, n_agents = actions.shape[0], mask.shape[0]
        per_agent = actions.reshape(batch, n_agents, dim)
        # Rows (b, c, m): one small matrix product per sample for every group and agent at once.
        rows = queries.reshape(n_groups, n_agents, batch, dim).permute(2, 0, 1, 3).reshape(batch, -1, dim)
        weights = th.bmm(rows, per_agent.transpose(1, 2))  # scores, (B, C * M, N)
        weights.view(batch, n_groups, n_agents, n_agents).masked_fill_(mask, float("-inf"))
        weights.sub_(weights.amax(dim=2, keepdim=True)).exp_()
        weights.div_(weights.sum(dim=2, keepdim=True))
        mixed = th.bmm(weights, per_agent)  # (B, C * M, d)
        ctx.save_for_backward(rows, per_agent, weights)
        ctx.shape = (n_groups, n_agents, batch, dim, n_agents_batch)
        ctx.mark_non_differentiable(weights)
        return mixed.permute(1, 0, 2), weights

    @staticmethod
    def backward(ctx: Any, grad_mixed: th.Tensor, _grad_weights: Any) -> tuple[th.Tensor | None, ...]:
        rows, per_agent, weights = ctx.saved_tensors
        n_groups, n_agents, batch, dim, n_agents_batch = ctx.shape
        grad_rows = grad_mixed.permute(1, 0, 2)  # (B, C * M, d)
        grad_weights = th.bmm(grad_rows, per_agent.transpose(1, 2))
        # Softmax backward; the masked entries have weight 0 and get no gradient.
        grad_scores = grad_weights.sub_((grad_weights * weights).sum(dim=2, keepdim=True)).mul_(weights)
        grad_queries = grad_actions = None
        if ctx.needs_input_grad[0]:
            grad_queries = (
                th.bmm(grad_scores, per_agent)
                .reshape(batch, n_groups, n_agents, dim)
                .permute(1, 2, 0, 3)
                .reshape(n_groups, n_agents_batch, dim)
            )
        if ctx.needs_input_grad[1]:
            grad_actions = th.bmm(weights.transpose(1, 2), grad_rows) + th.bmm(grad_scores.transpose(1, 2), rows)
            grad_actions = grad_actions.reshape(batch, n_agents * dim)
        return grad_queries, grad_actions, None


def masked_attention_mix(queries: th.Tensor, actions: th.Tensor, mask: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """
    Attention of each agent over the others' action blocks: ``abar_m = sum_n w_mn a_n`` with
    ``w_m = softmax_n(q_m . a_n)`` over the agents ``n`` that ``mask[m]`` does not exclude.

    :param queries: Queries in the action space, shape ``(C, M * B, d)`` (rows ``(m, b)`` per group
        ``c``; ``M`` agents, batch ``B``).
    :param actions: Joint actions, shape ``(B, M * d)`` (agent-major).
    :param mask: ``(M, M)`` booleans, ``True`` where agent ``m`` must not attend to agent ``n``; every
        row must leave at least one agent (a fully masked row has no softmax).
    :return: ``abar``, shape ``(C * M, B, d)`` (member ``c * M + m``), and the weights (not
        differentiable), shape ``(B, C * M, M)``.
    """
    if th.compiler.is_compiling():
        return _masked_attention_mix_plain(queries, actions, mask)
    if autocast_dtype(queries) is not None:  # float32: a softmax over 7 agents is no place for 8-bit mantissas
        with th.autocast(queries.device.type, enabled=False):
            return _MaskedAttentionMix.apply(queries.float(), actions.float(), mask)
    return _MaskedAttentionMix.apply(queries, actions, mask)


def _masked_attention_mix_plain(queries: th.Tensor, actions: th.Tensor, mask: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """:func:`masked_attention_mix` in plain differentiable operations (what ``torch.compile`` traces)."""
    n_groups, _, dim = queries.shape
    batch, n_agents = actions.shape[0], mask.shape[0]
    per_agent = actions.reshape(batch, n_agents, dim)
    rows = queries.reshape(n_groups, n_agents, batch, dim).permute(2, 0, 1, 3).reshape(batch, -1, dim)
    scores = th.bmm(rows, per_agent.transpose(1, 2)).view(batch, n_groups, n_agents, n_agents)
    weights = th.softmax(scores.masked_fill(mask, float("-inf")), dim=3).view(batch, n_groups * n_agents, n_agents)
    return th.bmm(weights, per_agent).permute(1, 0, 2), weights.detach()
