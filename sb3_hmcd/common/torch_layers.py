"""Per-agent networks evaluated for all agents at once.

``K`` independent networks (one per agent, or one per agent and twin critic) are stored as stacked
weights of shape ``(K, in, out)`` and evaluated with one batched matrix product per layer on inputs
of shape ``(K, batch, in)``. There is no Python loop over agents in the forward or backward pass, and
the parameters of different members never mix, so one optimizer can serve all of them (Adam is
element-wise).

On a CPU these layers are bound by passes over their ``(K, batch, width)`` activations more than by
FLOPs, so narrow layers avoid some: a narrow input takes the bias as an extra weight row (no
broadcast of the bias into the wide output) and a one-wide output (the Q heads) gets its input
gradient as a broadcast product rather than a matrix product with inner dimension 1, and in a
:class:`BatchedSequential` a ReLU followed by a layer applies its mask in place to the layer's input
gradient (:mod:`sb3_hmcd.common.autograd_ops`). tests/test_algo_fused_ops.py checks every path against the
plain definition.
"""

from __future__ import annotations

import math

import torch as th
from torch import nn

from sb3_hmcd.common.autograd_ops import relu_linear, scalar_output

__all__ = [
    "AgentInputs",
    "BatchedLinear",
    "BatchedSequential",
    "MembersToBatch",
    "create_batched_mlp",
    "is_fusable_relu",
    "make_activation",
    "run_layers",
]


class BatchedLinear(nn.Module):
    """
    ``K`` independent affine maps ``y_k = x_k W_k + b_k`` computed in one batched matrix product.

    Each member is initialised like :class:`torch.nn.Linear` (uniform in ``+-1/sqrt(in_features)``).

    :param n_members: Number ``K`` of independent layers.
    :param in_features: Input size of each member.
    :param out_features: Output size of each member.
    :param bias: Whether to learn an additive bias.
    """

    def __init__(self, n_members: int, in_features: int, out_features: int, bias: bool = True):
        super().__init__()
        self.n_members = n_members
        self.in_features = in_features
        self.out_features = out_features
        self.weight = nn.Parameter(th.empty(n_members, in_features, out_features))
        self.bias = nn.Parameter(th.empty(n_members, 1, out_features)) if bias else None
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """Draw every member's weights as ``nn.Linear`` does."""
        bound = 1.0 / math.sqrt(self.in_features) if self.in_features > 0 else 0.0
        nn.init.uniform_(self.weight, -bound, bound)
        if self.bias is not None:
            nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: th.Tensor) -> th.Tensor:
        """
        :param x: Inputs of shape ``(K, batch, in_features)`` (an expanded view is fine).
        :return: Outputs of shape ``(K, batch, out_features)``.
        """
        if self.out_features == 1:
            return scalar_output(x, self.weight, self.bias)
        if self.bias is None:
            return th.bmm(x, self.weight)
        if self._folds_bias():
            return self.forward_concat([x])
        return th.baddbmm(self.bias, x, self.weight)

    def forward_concat(self, parts: list[th.Tensor]) -> th.Tensor:
        """
        The layer applied to the concatenation of ``parts`` along the feature dimension.

        For narrow inputs the bias enters as a weight row against an appended column of ones, in the
        same concatenation: that costs a copy of the narrow input instead of a pass over the wide
        output to broadcast the bias into it.

        :param parts: Tensors of shape ``(K, batch, in_i)`` with ``sum in_i = in_features``.
        :return: Outputs of shape ``(K, batch, out_features)``.
        """
        if self.bias is None or not self._folds_bias():
            return self(th.cat(parts, dim=2))
        first = parts[0]
        ones = first.new_ones(1, 1, 1).expand(first.shape[0], first.shape[1], 1)
        # [x_k, 1] @ [W_k; b_k] = x_k W_k + b_k
        return th.bmm(th.cat([*parts, ones], dim=2), th.cat([self.weight, self.bias], dim=1))

    def _folds_bias(self) -> bool:
        """Whether copying the input once more is cheaper than broadcasting the bias into the output."""
        return self.out_features >= 4 * (self.in_features + 1)

    def extra_repr(self) -> str:
        return (
            f"n_members={self.n_members}, in_features={self.in_features}, "
            f"out_features={self.out_features}, bias={self.bias is not None}"
        )


def is_fusable_relu(module: nn.Module) -> bool:
    """Whether ``module`` is a ReLU that may overwrite its input (see :func:`make_activation`)."""
    return isinstance(module, nn.ReLU) and module.inplace


class BatchedSequential(nn.Sequential):
    """
    :class:`torch.nn.Sequential` for stacks of :class:`BatchedLinear` layers, with two shortcuts that
    compute the same function:

    - an in-place ReLU followed by a layer runs as one :func:`~sb3_hmcd.common.autograd_ops.relu_linear`
      (the ReLU's backward pass is done in place on the layer's input gradient);
    - :meth:`forward_concat` lets the first layer take the concatenation of its inputs.

    The modules and their state-dict keys are those of the plain ``nn.Sequential``.
    """

    def forward(self, x: th.Tensor) -> th.Tensor:
        return run_layers(list(self), x)

    def forward_concat(self, parts: list[th.Tensor]) -> th.Tensor:
        """``self(th.cat(parts, dim=2))``, the concatenation done by the first layer if it can."""
        first, *rest = list(self)
        if not isinstance(first, BatchedLinear):
            return self(th.cat(parts, dim=2))
        return run_layers(rest, first.forward_concat(parts))


def run_layers(layers: list[nn.Module], x: th.Tensor) -> th.Tensor:
    """
    Apply ``layers`` in order, an in-place ReLU and the :class:`BatchedLinear` after it as one
    :func:`~sb3_hmcd.common.autograd_ops.relu_linear` (what :class:`BatchedSequential` runs).
    """
    index = 0
    while index < len(layers):
        layer = layers[index]
        following = layers[index + 1] if index + 1 < len(layers) else None
        if is_fusable_relu(layer) and isinstance(following, BatchedLinear):
            x = relu_linear(x, following.weight, following.bias)
            index += 2
        else:
            x = layer(x)
            index += 1
    return x


def create_batched_mlp(
    n_members: int,
    input_dim: int,
    output_dim: int,
    net_arch: list[int],
    activation_fn: type[nn.Module] = nn.ReLU,
    squash_output: bool = False,
) -> list[nn.Module]:
    """
    The batched counterpart of :func:`stable_baselines3.common.torch_layers.create_mlp`.

    :param n_members: Number of independent MLPs.
    :param input_dim: Input size of each MLP.
    :param output_dim: Output size; ``<= 0`` for no output layer (a latent network).
    :param net_arch: Hidden layer sizes.
    :param activation_fn: Activation after each hidden layer.
    :param squash_output: Whether to end with a ``Tanh``.
    :return: The layers, to be wrapped in :class:`BatchedSequential`; they map ``(K, B, input_dim)`` to
        ``(K, B, output_dim)``.
    """
    modules: list[nn.Module] = []
    last = input_dim
    for width in net_arch:
        modules += [BatchedLinear(n_members, last, width), make_activation(activation_fn)]
        last = width
    if output_dim > 0:
        modules.append(BatchedLinear(n_members, last, output_dim))
    if squash_output:
        modules.append(nn.Tanh())
    return modules


def make_activation(activation_fn: type[nn.Module]) -> nn.Module:
    """
    Instantiate an activation that follows a layer; ReLU runs in place (the layer's output is a fresh
    tensor that nothing else reads), which saves one large allocation per layer.
    """
    return nn.ReLU(inplace=True) if activation_fn is nn.ReLU else activation_fn()


class AgentInputs(nn.Module):
    """
    Give each of ``N`` agent networks its input: the whole state, or its local slice of it.

    :param n_agents: Number of agents ``N``.
    :param local_indices: ``None`` for the global state (every agent sees all of it), else an integer
        tensor of shape ``(N, L)``: agent ``m`` sees ``features[:, local_indices[m]]``.
    """

    def __init__(self, n_agents: int, local_indices: th.Tensor | None = None):
        super().__init__()
        self.n_agents = n_agents
        self.local_indices: th.Tensor | None
        # Derived from the layout, so not part of the state dict.
        self.register_buffer("local_indices", local_indices, persistent=False)

    def forward(self, features: th.Tensor) -> th.Tensor:
        """
        :param features: Global state, shape ``(B, S)``.
        :return: Per-agent inputs, shape ``(N, B, S)`` (an expanded view) or ``(N, B, L)``.
        """
        if self.local_indices is None:
            return features.unsqueeze(0).expand(self.n_agents, *features.shape)
        batch = features.shape[0]
        local = features[:, self.local_indices.reshape(-1)].reshape(batch, self.n_agents, -1)
        return local.transpose(0, 1)


class MembersToBatch(nn.Module):
    """
    Reorder per-agent outputs ``(N, B, d)`` into the agent-major layout ``(B * N, d)``.

    Row ``b * N + m`` holds agent ``m``'s output for sample ``b``, so a ``reshape(B, N * d)`` gives
    the joint action; Stable-Baselines3's per-row distributions then act per agent.
    """

    def forward(self, x: th.Tensor) -> th.Tensor:
        return x.transpose(0, 1).reshape(-1, x.shape[-1])
