"""``update_precision="bfloat16"``: the gradient step under ``torch.autocast`` against the float32 one.

The bfloat16 step must compute the same update up to bfloat16 rounding (8 bits of mantissa: relative
errors of a few 1e-3 per product), keep the Q-values, log-probabilities and losses in float32, leave the
rollout and the saved model in float32, and the float32 default must not be touched by it.
"""

from __future__ import annotations

from typing import Any

import pytest
import torch as th
from toy_env import make_toy_env, single_thread, toy_learner

from sb3_hmcd import HMCD, MADDPG, MASAC, SAL
from sb3_hmcd.common.autograd_ops import relu_linear, scalar_output
from sb3_hmcd.hmcd.attention_ops import masked_attention_mix, shared_input_products

_single_thread = pytest.fixture(autouse=True)(single_thread)
LEARNERS = [HMCD, MASAC, MADDPG, SAL]


def build(cls: type, **kwargs) -> Any:
    """A toy-env learner with 32 random warm-up slots in its buffer and no update yet, from seed 3."""
    return toy_learner(cls, 32, **kwargs)


def one_step_gradients(model) -> tuple[th.Tensor, th.Tensor]:
    """The critic's and the actor's parameter changes of one gradient step, from a fixed minibatch draw."""
    before_critic = th.cat([p.detach().flatten().clone() for p in model.critic.parameters()])
    before_actor = th.cat([p.detach().flatten().clone() for p in model.actor.parameters()])
    model.set_random_seed(5)  # the minibatch and the actor's noise: the same draws for both precisions
    model.train(1, model.batch_size)
    critic = th.cat([p.detach().flatten() for p in model.critic.parameters()]) - before_critic
    actor = th.cat([p.detach().flatten() for p in model.actor.parameters()]) - before_actor
    return critic, actor


@pytest.mark.parametrize("cls", LEARNERS)
def test_a_bfloat16_step_is_the_float32_step_up_to_rounding(cls: type) -> None:
    full, low = build(cls), build(cls, update_precision="bfloat16")
    for a, b in zip(full.policy.parameters(), low.policy.parameters(), strict=True):
        assert th.equal(a, b)  # same seed, same warm-up: the same networks before the step
    (critic_full, actor_full), (critic_low, actor_low) = one_step_gradients(full), one_step_gradients(low)
    for name, exact, rounded in (("critic", critic_full, critic_low), ("actor", actor_full, actor_low)):
        assert rounded.dtype == th.float32 and th.isfinite(rounded).all()
        assert not th.equal(exact, rounded), f"{name}: the bfloat16 step computed nothing in bfloat16"
        # Adam's first step moves each weight by about lr * sign(gradient): rounding flips the sign only of
        # gradients near zero, so the two steps point the same way.
        cosine = th.nn.functional.cosine_similarity(exact, rounded, dim=0)
        assert cosine > 0.9, f"{name}: cosine {cosine:.3f} between the float32 and bfloat16 updates"
    for model in (full, low):
        assert all(p.dtype == th.float32 for p in model.policy.parameters())


@pytest.mark.parametrize("cls", [HMCD, MASAC])
def test_the_critics_heads_and_the_log_probabilities_stay_float32(cls: type) -> None:
    model = build(cls, update_precision="bfloat16")
    obs = th.rand(5, model.observation_space.shape[0])
    actions = th.rand(5, model.action_space.shape[0]) * 2 - 1
    with model._forward_precision():
        q_values = model.critic(obs, actions)
        _, log_prob = model.actor.action_log_prob(obs)
    assert all(q.dtype == th.float32 for q in q_values)
    assert log_prob.dtype == th.float32
    with th.no_grad():
        exact = model.critic(obs, actions)[0]
    # One bfloat16 rounding of every input and weight of the hidden layers: about 1% of the Q-values' size.
    assert th.allclose(q_values[0].detach(), exact, rtol=0.05, atol=0.05 * float(exact.abs().max()))


def test_the_fused_layers_under_autocast() -> None:
    """``relu_linear`` runs plain bfloat16 products, its scalar heads float32; ``shared_input_products`` runs its
    fused function in bfloat16 (the gradients come back in float32); the attention mix stays float32. Each
    against float32 to bfloat16's rounding."""
    generator = th.Generator().manual_seed(0)
    x = th.randn(4, 8, 5, generator=generator, requires_grad=True)
    weight, bias = th.randn(4, 5, 6, generator=generator, requires_grad=True), th.randn(4, 1, 6, generator=generator)
    head = th.randn(4, 5, 1, generator=generator, requires_grad=True)
    side = th.randn(2, 5, 3, generator=generator, requires_grad=True)
    queries, actions = th.randn(2, 2 * 8, 3, generator=generator), th.rand(8, 2 * 3, generator=generator)
    mask = th.eye(2, dtype=th.bool)
    with th.autocast("cpu", dtype=th.bfloat16):
        hidden = relu_linear(x.clone(), weight, bias)
        q = scalar_output(x, head, None)
        product, side_product = shared_input_products(x, weight, side)
        mixed, _ = masked_attention_mix(queries, actions, mask)
    assert hidden.dtype == product.dtype == side_product.dtype == th.bfloat16
    assert q.dtype == mixed.dtype == th.float32
    (hidden.float().sum() + q.sum() + product.float().sum() + side_product.float().sum()).backward()
    assert x.grad is not None and weight.grad is not None and head.grad is not None and side.grad is not None
    assert x.grad.dtype == weight.grad.dtype == side.grad.dtype == th.float32
    with th.no_grad():
        exact_products = shared_input_products(x, weight, side)
        exact_mixed, _ = masked_attention_mix(queries, actions, mask)
        exact_hidden = th.relu(x) @ weight + bias
    for low, exact in ((hidden, exact_hidden), (product, exact_products[0]), (side_product, exact_products[1])):
        assert th.allclose(low.float(), exact, rtol=3e-2, atol=3e-2 * float(exact.abs().max()))
    assert th.equal(mixed, exact_mixed)


def test_update_precision_saves_and_loads(tmp_path) -> None:
    model = build(HMCD, update_precision="bfloat16")
    model.save(tmp_path / "model.zip")
    loaded = HMCD.load(tmp_path / "model.zip", env=make_toy_env(n_uavs=3))
    assert loaded.update_precision == "bfloat16"
    loaded.learn(4, reset_num_timesteps=False)  # trains on in the same precision


@pytest.mark.parametrize("value", ["float16", "bf16", 16, None, ["bfloat16"]])
def test_a_bad_update_precision_is_refused_by_name(value) -> None:
    with pytest.raises(ValueError, match="update_precision"):
        HMCD("MlpPolicy", make_toy_env(n_uavs=2), update_precision=value)


def test_the_scalar_head_under_autocast_is_the_float32_head_with_its_own_backward() -> None:
    """Under autocast the Q-value heads run float32 through the same function as outside it (its input gradient
    the broadcast product, not a product with inner dimension 1): values and gradients bit for bit."""
    generator = th.Generator().manual_seed(1)
    x = th.randn(4, 8, 5, generator=generator, requires_grad=True)
    head, bias = th.randn(4, 5, 1, generator=generator, requires_grad=True), th.randn(4, 1, 1, generator=generator)
    with th.autocast("cpu", dtype=th.bfloat16):
        q = scalar_output(x, head, bias)
    assert q.grad_fn is not None and "ScalarOutput" in type(q.grad_fn).__name__
    (q * th.arange(8.0).view(1, 8, 1)).sum().backward()
    low_grads = (x.grad.clone(), head.grad.clone())
    x.grad, head.grad = None, None
    exact = scalar_output(x, head, bias)
    (exact * th.arange(8.0).view(1, 8, 1)).sum().backward()
    assert th.equal(q, exact) and th.equal(low_grads[0], x.grad) and th.equal(low_grads[1], head.grad)
