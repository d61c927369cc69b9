"""The fast forms of the critics and layers against the paper's equations written out per agent.

The attention critic computes eq. 28 through ``W_q W_k^T`` and folds ``W_v`` into ``f``'s first
layer, some layers fold their bias into the matrix product, and two custom autograd functions
hand-write their backward passes. Here every one of them is compared, in float64, with a plain
per-agent, per-twin computation of eqs. 27-28 (values and gradients) or checked by ``gradcheck``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN
from toy_env import single_thread

from sb3_hmcd.common.autograd_ops import relu_linear, scalar_output
from sb3_hmcd.common.critics import CentralisedCritic
from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.policies import MultiAgentPolicy
from sb3_hmcd.common.torch_layers import BatchedLinear, BatchedSequential, create_batched_mlp
from sb3_hmcd.hmcd import AttentionCritic, HMCDPolicy
from sb3_hmcd.hmcd.attention_ops import masked_attention_mix, shared_input_products

_single_thread = pytest.fixture(autouse=True)(single_thread)


def make_critic(n_agents: int, critic_type: str, net_arch: list[int], attention_dim: int = 8) -> th.nn.Module:
    obs_space = spaces.Box(-1.0, 1.0, (3 * n_agents + 4,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (4 * n_agents,), np.float32)
    policy = HMCDPolicy(
        obs_space,
        act_space,
        lambda _: 1e-3,
        net_arch=net_arch,
        layout=AgentLayout(n_agents, 4, 3 * n_agents + 4, per_agent_obs=3, shared_obs=4),
        attention=critic_type == "attention",
        attention_dim=attention_dim,
    )
    return policy.critic.double()


def inputs(n_agents: int, size: int = 6, seed: int = 0) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    gen = th.Generator().manual_seed(seed)
    # SB3's preprocessing casts Box observations to float32: start from values it leaves unchanged.
    obs = (th.rand(size, 3 * n_agents + 4, generator=gen) * 2 - 1).double()
    actions = th.rand(size, 4 * n_agents, generator=gen, dtype=th.float64) * 2 - 1
    fresh = th.rand(size, 4 * n_agents, generator=gen, dtype=th.float64) * 2 - 1
    return obs, actions, fresh


def attention_reference(critic: AttentionCritic, obs: th.Tensor, actions: th.Tensor, own: th.Tensor) -> list:
    """Eqs. 27-28 for each twin c and agent m, one at a time, with queries, keys and values formed."""
    n_agents, d = critic.n_agents, critic.agent_action_dim
    blocks, own_blocks = actions.reshape(-1, n_agents, d), own.reshape(-1, n_agents, d)
    out = []
    for c in range(critic.n_critics):
        w_q, w_k, w_v = critic.query.weight[c], critic.key.weight[c], critic.value.weight[c]
        columns = []
        for m in range(n_agents):
            k = c * n_agents + m
            g_in = th.cat([obs, own_blocks[:, m]], dim=1)
            h = th.relu(g_in @ critic.g[0].weight[k] + critic.g[0].bias[k])  # g_m, one layer
            if n_agents > 1:
                q = h @ w_q
                others = [n for n in range(n_agents) if n != m]
                keys = th.stack([blocks[:, n] @ w_k for n in others], dim=1)  # (B, N-1, d_k)
                values = th.stack([blocks[:, n] @ w_v for n in others], dim=1)
                weights = th.softmax((keys @ q.unsqueeze(-1)).squeeze(-1) / math.sqrt(critic.attention_dim), dim=1)
                x = (weights.unsqueeze(-1) * values).sum(dim=1)
            else:
                x = th.zeros(obs.shape[0], critic.attention_dim, dtype=obs.dtype)
            f_weight = th.cat([critic.f_in.weight[k], critic.f_in_attention.weight[k]], dim=0)
            hidden = th.cat([h, x], dim=1) @ f_weight + critic.f_in.bias[k]  # f_m: [ReLU, layer]s
            for layer in critic.f_out:
                hidden = (
                    hidden @ layer.weight[k] + layer.bias[k] if isinstance(layer, BatchedLinear) else th.relu(hidden)
                )
            columns.append(hidden.squeeze(-1))
        out.append(th.stack(columns, dim=1))
    return out


@pytest.mark.parametrize(("n_agents", "net_arch"), [(1, [8, 6]), (2, [8, 6]), (4, [10, 12]), (3, [9, 7, 5])])
def test_attention_critic_matches_eqs_27_28_with_gradients(n_agents: int, net_arch: list[int]) -> None:
    critic = make_critic(n_agents, "attention", net_arch)
    assert isinstance(critic, AttentionCritic)
    obs, actions, fresh = inputs(n_agents)
    for own in (None, fresh):
        fast_own = own.clone().requires_grad_(True) if own is not None else None
        ref_own = own.clone().requires_grad_(True) if own is not None else actions
        wrt_own = [fast_own] if fast_own is not None else []
        fast = critic(obs, actions, own_actions=fast_own)
        fast_grads = th.autograd.grad(
            sum(q.square().sum() for q in fast), [*critic.parameters(), *wrt_own], allow_unused=True
        )
        ref = attention_reference(critic, obs, actions, ref_own)
        wrt_ref = [ref_own] if own is not None else []
        ref_grads = th.autograd.grad(
            sum(q.square().sum() for q in ref), [*critic.parameters(), *wrt_ref], allow_unused=True
        )
        for a, b in zip(fast, ref):
            th.testing.assert_close(a, b, rtol=1e-10, atol=1e-12)
        names = [name for name, _ in critic.named_parameters()] + ["own_actions"]
        for name, a, b in zip(names, fast_grads, ref_grads):
            if b is None or a is None:  # unused on one side: must be zero on the other
                assert all(g is None or th.count_nonzero(g) == 0 for g in (a, b)), name
            else:
                th.testing.assert_close(a, b, rtol=1e-9, atol=1e-12, msg=f"gradient of {name}")


def test_attention_weights_are_softmax_over_the_other_agents() -> None:
    critic = make_critic(3, "attention", [8, 6])
    obs, actions, _ = inputs(3)
    critic(obs, actions)
    weights = critic.latest_attention
    assert weights is not None and weights.shape == (2, 6, 3, 3)
    th.testing.assert_close(weights.sum(-1), th.ones(2, 6, 3, dtype=th.float64))
    assert th.all(th.diagonal(weights, dim1=-2, dim2=-1) == 0)
    # attend() gives x_m = sum_n w_mn a_n W_v for the same weights.
    with th.no_grad():
        hidden = critic.g[1](critic.g[0](th.cat([obs.expand(6, -1, -1), critic._own_per_member(actions)], dim=2)))
        x = critic.attend(hidden, actions)
        blocks = actions.reshape(6, 3, 4)
        expected = th.einsum("cbmn,bnd,cde->cmbe", critic.latest_attention, blocks, critic.value.weight)
    th.testing.assert_close(x, expected.reshape(6, 6, -1))


def test_centralised_critic_matches_per_agent_mlps() -> None:
    critic = make_critic(3, "mlp", [8, 6])
    assert isinstance(critic, CentralisedCritic)
    obs, actions, fresh = inputs(3)
    q_fast = critic(obs, actions, own_actions=fresh)
    layers = [layer for layer in critic.q_net if isinstance(layer, BatchedLinear)]
    for c, q in enumerate(q_fast):
        for m in range(3):
            k = c * 3 + m
            joint = actions.clone().reshape(-1, 3, 4)
            joint[:, m] = fresh.reshape(-1, 3, 4)[:, m]
            hidden = th.cat([obs, joint.reshape(-1, 12)], dim=1)
            for index, layer in enumerate(layers):
                hidden = hidden @ layer.weight[k] + layer.bias[k]
                if index < len(layers) - 1:
                    hidden = th.relu(hidden)
            th.testing.assert_close(q[:, m], hidden.squeeze(-1), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(("in_features", "out_features"), [(3, 40), (9, 40), (40, 9), (5, 1)])
def test_batched_linear_paths_agree_with_the_definition(in_features: int, out_features: int) -> None:
    """Folded bias (narrow inputs), plain baddbmm and the scalar head all compute x W + b."""
    layer = BatchedLinear(3, in_features, out_features).double()
    x = th.randn(3, 7, in_features, dtype=th.float64, requires_grad=True)
    out = layer(x)
    expected = th.stack([x[k] @ layer.weight[k] + layer.bias[k] for k in range(3)])
    th.testing.assert_close(out, expected)
    grads = th.autograd.grad(out.square().sum(), [x, layer.weight, layer.bias])
    expected_grads = th.autograd.grad(expected.square().sum(), [x, layer.weight, layer.bias])
    for a, b in zip(grads, expected_grads):
        th.testing.assert_close(a, b)
    split = in_features // 2
    th.testing.assert_close(layer.forward_concat([x[..., :split], x[..., split:]]), expected)


def test_hand_written_backward_passes_pass_gradcheck() -> None:
    gen = th.Generator().manual_seed(1)
    x = th.randn(4, 5, 6, dtype=th.float64, generator=gen, requires_grad=True)
    w = th.randn(4, 6, 1, dtype=th.float64, generator=gen, requires_grad=True)
    b = th.randn(4, 1, 1, dtype=th.float64, generator=gen, requires_grad=True)
    assert th.autograd.gradcheck(scalar_output, (x, w, b))
    assert th.autograd.gradcheck(scalar_output, (x, w, None))
    # hidden (K = 2 twins x 2 agents, B, g), per-member weight (K, g, f), per-twin side weight (2, g, d)
    hidden = th.randn(4, 5, 6, dtype=th.float64, generator=gen, requires_grad=True)
    weight = th.randn(4, 6, 3, dtype=th.float64, generator=gen, requires_grad=True)
    side = th.randn(2, 6, 2, dtype=th.float64, generator=gen, requires_grad=True)
    assert th.autograd.gradcheck(shared_input_products, (hidden, weight, side))
    # Only one of the two outputs used.
    assert th.autograd.gradcheck(lambda h, w, s: shared_input_products(h, w, s)[1], (hidden, weight, side))
    assert th.autograd.gradcheck(lambda h, w, s: shared_input_products(h, w, s)[0], (hidden, weight, side))


def test_relu_linear_passes_gradcheck_and_applies_the_relu_in_place() -> None:
    gen = th.Generator().manual_seed(3)
    pre = th.randn(3, 6, 5, dtype=th.float64, generator=gen, requires_grad=True)
    for n_out in (1, 4):
        w = th.randn(3, 5, n_out, dtype=th.float64, generator=gen, requires_grad=True)
        b = th.randn(3, 1, n_out, dtype=th.float64, generator=gen, requires_grad=True)
        # The function overwrites its input, so gradcheck hands it a copy.
        assert th.autograd.gradcheck(lambda p, w, b: relu_linear(p.clone(), w, b), (pre, w, b))
        assert th.autograd.gradcheck(lambda p, w: relu_linear(p.clone(), w, None), (pre, w))
        # The overwritten input is the ReLU's output, and gradients through it are counted too.
        copy = pre.clone()
        out = relu_linear(copy, w, b)
        th.testing.assert_close(copy, th.relu(pre))
        th.testing.assert_close(out, th.baddbmm(b, th.relu(pre), w))
        grads = th.autograd.grad(out.sum() + copy.square().sum(), [pre, w])
        expected = th.autograd.grad(th.baddbmm(b, th.relu(pre), w).sum() + th.relu(pre).square().sum(), [pre, w])
        for got, want in zip(grads, expected):
            th.testing.assert_close(got, want)
    hidden = th.randn(4, 5, 6, dtype=th.float64, generator=gen, requires_grad=True)
    weight = th.randn(4, 6, 3, dtype=th.float64, generator=gen, requires_grad=True)
    side = th.randn(2, 6, 2, dtype=th.float64, generator=gen, requires_grad=True)
    fused = th.autograd.gradcheck(
        lambda h, w, s: shared_input_products(h.clone(), w, s, relu_input=True), (hidden, weight, side)
    )
    assert fused
    product, side_product = shared_input_products(hidden.clone(), weight, side, relu_input=True)
    th.testing.assert_close(product, th.bmm(th.relu(hidden), weight))
    th.testing.assert_close(side_product, th.bmm(th.relu(hidden).reshape(2, -1, 6), side))


def _autograd_node_names(tensor: th.Tensor) -> set[str]:
    names, stack, seen = set(), [tensor.grad_fn], set()
    while stack:
        node = stack.pop()
        if node is None or node in seen:
            continue
        seen.add(node)
        names.add(type(node).__name__)
        stack.extend(next_node for next_node, _ in node.next_functions)
    return names


def test_batched_sequential_fuses_relu_into_the_next_layer_and_matches_nn_sequential() -> None:
    gen = th.Generator().manual_seed(4)
    layers = create_batched_mlp(3, 5, 2, [7, 6], th.nn.ReLU)
    fused, plain = BatchedSequential(*layers).double(), th.nn.Sequential(*layers).double()
    assert list(fused.state_dict()) == list(plain.state_dict())
    x = th.randn(3, 4, 5, dtype=th.float64, generator=gen, requires_grad=True)
    out, expected = fused(x), plain(x.clone())
    th.testing.assert_close(out, expected)
    assert "ReluBackward0" not in _autograd_node_names(out)
    assert "ReluBackward0" in _autograd_node_names(expected)
    params = [x, *fused.parameters()]
    for got, want in zip(
        th.autograd.grad(out.square().sum(), params), th.autograd.grad(expected.square().sum(), params)
    ):
        th.testing.assert_close(got, want)
    # Other activations run unfused.
    tanh_net = BatchedSequential(*create_batched_mlp(3, 5, 2, [7], th.nn.Tanh)).double()
    th.testing.assert_close(tanh_net(x), th.nn.Sequential(*tanh_net)(x))


def test_masked_attention_mix_matches_softmax_attention_and_passes_gradcheck() -> None:
    gen = th.Generator().manual_seed(2)
    n_groups, n_agents, batch, dim = 2, 3, 5, 4
    queries = th.randn(n_groups, n_agents * batch, dim, dtype=th.float64, generator=gen, requires_grad=True)
    actions = th.randn(batch, n_agents * dim, dtype=th.float64, generator=gen, requires_grad=True)
    mask = th.eye(n_agents, dtype=th.bool)
    mixed, weights = masked_attention_mix(queries, actions, mask)
    per_agent = actions.reshape(batch, n_agents, dim)
    q = queries.reshape(n_groups, n_agents, batch, dim)
    scores = th.einsum("cmbd,bnd->cbmn", q, per_agent).masked_fill(mask, float("-inf"))
    expected_weights = th.softmax(scores, dim=-1)
    expected = th.einsum("cbmn,bnd->cmbd", expected_weights, per_agent).reshape(n_groups * n_agents, batch, dim)
    th.testing.assert_close(mixed, expected)
    th.testing.assert_close(weights.view(batch, n_groups, n_agents, n_agents).transpose(0, 1), expected_weights)
    assert th.autograd.gradcheck(lambda q, a: masked_attention_mix(q, a, mask)[0], (queries, actions))


def test_actor_heads_in_one_product_match_sb3s_separate_heads() -> None:
    obs_space = spaces.Box(-1.0, 1.0, (3 * 3 + 4,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (4 * 3,), np.float32)
    actor = MultiAgentPolicy(obs_space, act_space, lambda _: 1e-3, net_arch=[8, 6], layout=AgentLayout(3, 4, 13)).actor
    with th.no_grad():
        actor.log_std[0].bias.fill_(-30.0)  # below SB3's LOG_STD_MIN for half of the outputs
        actor.log_std[0].bias[:, :, :2] = 5.0  # above LOG_STD_MAX
    obs = th.rand(5, 13) * 2 - 1
    mean, log_std, extra = actor.get_action_dist_params(obs)
    latent = actor.latent_pi(actor.extract_features(obs, actor.features_extractor))
    th.testing.assert_close(mean, actor.mu(latent))
    th.testing.assert_close(log_std, th.clamp(actor.log_std(latent), LOG_STD_MIN, LOG_STD_MAX))
    assert extra == {} and log_std.min() == LOG_STD_MIN and log_std.max() == LOG_STD_MAX
