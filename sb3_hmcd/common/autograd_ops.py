"""Autograd functions with hand-written backward passes for the batched per-agent networks.

On a CPU the per-agent networks are bound by passes over their ``(K, batch, width)`` activations
and by the count of small operations more than by FLOPs. Each function here computes what a few
plain torch operations would, with fewer passes or fewer operations in its backward pass;
``tests/test_algo_fused_ops.py`` checks each against the plain definition with ``gradcheck``.

Under ``torch.compile`` (:func:`torch.compiler.is_compiling`) each function runs its plain definition
instead: inductor fuses those operations itself, and Dynamo cannot trace an autograd function that overwrites
its input in place. Under ``torch.autocast`` (the learners' ``update_precision="bfloat16"``) the scalar heads
run in float32 and :func:`relu_linear` as plain operations in autocast's dtypes; a fused function may instead
run whole in autocast's dtype through :func:`in_autocast_dtype` (inputs cast once, autocast off inside, so
that its backward pass runs in that dtype too), as HMCD's shared-input products do.
"""

from __future__ import annotations

from typing import Any

import torch as th

__all__ = ["autocast_dtype", "in_autocast_dtype", "mask_by_relu_", "relu_linear", "scalar_output"]

_relu_backward_ = th.ops.aten.threshold_backward.grad_input


def mask_by_relu_(grad: th.Tensor, relu_output: th.Tensor) -> th.Tensor:
    """ReLU's backward in place: zero ``grad`` where the ReLU's output is 0 (one pass, no new tensor)."""
    return _relu_backward_(grad, relu_output, 0, grad_input=grad)


def autocast_dtype(x: th.Tensor) -> th.dtype | None:
    """The dtype ``torch.autocast`` runs matrix products in on ``x``'s device, or ``None`` outside autocast."""
    device = x.device.type
    return th.get_autocast_dtype(device) if th.is_autocast_enabled(device) else None


def in_autocast_dtype(
    function: type[th.autograd.Function], dtype: th.dtype, tensors: tuple[th.Tensor | None, ...], *constants: Any
) -> Any:
    """``function.apply(*tensors, *constants)`` with every tensor cast to ``dtype`` and autocast off inside.

    The casts are autograd operations (each gradient comes back in its input's own dtype), and with autocast
    off the function's forward and hand-written backward passes both run in ``dtype``.
    """
    cast = tuple(None if t is None else t.to(dtype) for t in tensors)
    device = next(t for t in tensors if t is not None).device.type
    with th.autocast(device, enabled=False):
        return function.apply(*cast, *constants)


def _input_gradient(grad: th.Tensor, weight: th.Tensor) -> th.Tensor:
    """``grad_k W_k^T``, a fresh tensor; for one output the broadcast product (see :func:`scalar_output`)."""
    if weight.shape[2] == 1:
        return grad * weight.transpose(1, 2)
    return th.bmm(grad, weight.transpose(1, 2))


class _ScalarOutput(th.autograd.Function):
    @staticmethod
    def forward(ctx: Any, x: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
        ctx.save_for_backward(x, weight)
        ctx.has_bias = bias is not None
        return th.bmm(x, weight) if bias is None else th.baddbmm(bias, x, weight)

    @staticmethod
    def backward(ctx: Any, grad: th.Tensor) -> tuple[th.Tensor | None, ...]:
        x, weight = ctx.saved_tensors
        grad_x = _input_gradient(grad, weight) if ctx.needs_input_grad[0] else None
        grad_weight = th.bmm(x.transpose(1, 2), grad) if ctx.needs_input_grad[1] else None
        grad_bias = grad.sum(dim=1, keepdim=True) if ctx.has_bias and ctx.needs_input_grad[2] else None
        return grad_x, grad_weight, grad_bias


def scalar_output(x: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
    """
    ``x_k w_k + b_k`` for one output per member (the Q-value heads).

    The input gradient is the broadcast product ``grad_k w_k^T`` instead of a matrix product with
    inner dimension 1 (slower on CPU; docs/performance.md).

    :param x: Inputs, shape ``(K, B, H)``.
    :param weight: Weights, shape ``(K, H, 1)``.
    :param bias: Biases, shape ``(K, 1, 1)``, or ``None``.
    :return: Outputs, shape ``(K, B, 1)``; float32 under ``torch.autocast`` (Q-values and other scalar heads
        keep their precision: a bfloat16 Q-value near 40 is rounded to 0.25).
    """
    if th.compiler.is_compiling():
        return _affine(x.float(), weight, bias) if autocast_dtype(x) is not None else _affine(x, weight, bias)
    if autocast_dtype(x) is not None:
        with th.autocast(x.device.type, enabled=False):
            return _ScalarOutput.apply(x.float(), weight, bias)
    return _ScalarOutput.apply(x, weight, bias)


def _affine(x: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
    return th.bmm(x, weight) if bias is None else th.baddbmm(bias, x, weight)


class _ReluLinear(th.autograd.Function):
    @staticmethod
    def forward(
        ctx: Any, pre_activation: th.Tensor, weight: th.Tensor, bias: th.Tensor | None
    ) -> tuple[th.Tensor, th.Tensor]:
        ctx.set_materialize_grads(False)
        x = pre_activation.relu_()
        ctx.mark_dirty(pre_activation)
        ctx.save_for_backward(x, weight)
        ctx.has_bias = bias is not None
        return (th.bmm(x, weight) if bias is None else th.baddbmm(bias, x, weight)), x

    @staticmethod
    def backward(ctx: Any, grad: th.Tensor | None, grad_relu: th.Tensor | None) -> tuple[th.Tensor | None, ...]:
        x, weight = ctx.saved_tensors
        grad_pre = grad_weight = grad_bias = None
        if ctx.needs_input_grad[0] and (grad is not None or grad_relu is not None):
            if grad is None:
                grad_pre = grad_relu.clone()  # type: ignore[union-attr]
            else:
                grad_pre = _input_gradient(grad, weight)
                if grad_relu is not None:
                    grad_pre.add_(grad_relu)
            mask_by_relu_(grad_pre, x)
        if grad is not None:
            if ctx.needs_input_grad[1]:
                grad_weight = th.bmm(x.transpose(1, 2), grad)
            if ctx.has_bias and ctx.needs_input_grad[2]:
                grad_bias = grad.sum(dim=1, keepdim=True)
        return grad_pre, grad_weight, grad_bias


def relu_linear(pre_activation: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
    """
    ``relu(pre_k) W_k + b_k``, the ReLU applied in place to ``pre_activation``.

    Autograd would write ReLU's input gradient as a new tensor after the product's; here the ReLU
    mask is applied in place to the product's input gradient, one pass and one 4 MB tensor fewer per
    layer at the paper's sizes.

    :param pre_activation: Pre-activations, shape ``(K, B, H)``; overwritten by their ReLU.
    :param weight: Weights, shape ``(K, H, F)``.
    :param bias: Biases, shape ``(K, 1, F)``, or ``None``.
    :return: Outputs, shape ``(K, B, F)``.
    """
    if th.compiler.is_compiling():
        return _affine(th.relu(pre_activation), weight, bias)
    if autocast_dtype(pre_activation) is not None:  # plain operations (faster here than the fused ones in bf16)
        activation = th.relu(pre_activation)
        return scalar_output(activation, weight, bias) if weight.shape[2] == 1 else _affine(activation, weight, bias)
    return _ReluLinear.apply(pre_activation, weight, bias)[0]
