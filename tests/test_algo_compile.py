"""``compile_networks``: the compiled networks against the eager ones, save/load, and the eager fallback."""

from __future__ import annotations

import warnings

import pytest
import torch as th
from toy_env import make_toy_env, single_thread, toy_learner

from sb3_hmcd import HMCD, MASAC
from sb3_hmcd.common import compile as compile_module
from sb3_hmcd.common.compile import CompileFallbackWarning, _CompiledOrEager

_single_thread = pytest.fixture(autouse=True)(single_thread)

# Float32 networks whose sums inductor may reorder: outputs agree to rounding, and ten Adam steps later
# the parameters still agree far below the size of one step (lr 1e-3).
OUTPUT_ATOL = 1e-5
PARAMETER_ATOL = 1e-4


def build(cls: type, **kwargs) -> HMCD | MASAC:
    """A toy-env learner after 32 random slots and 8 gradient steps, from seed 3."""
    return toy_learner(cls, 40, **kwargs)


def wrapped(model: HMCD | MASAC) -> list[str]:
    names = []
    for name in ("actor", "actor_target", "critic", "critic_target"):
        module = getattr(model, name)
        if module is not None and any(isinstance(v, _CompiledOrEager) for v in vars(module).values()):
            names.append(name)
    return names


@pytest.mark.parametrize("cls", [HMCD, MASAC])
def test_compiled_networks_train_like_the_eager_ones(cls: type) -> None:
    eager, compiled = build(cls), build(cls, compile_networks=True)  # same seed: the same draws
    assert wrapped(eager) == []
    assert wrapped(compiled) == ["actor", "actor_target", "critic", "critic_target"]
    assert compiled.replay_buffer is not None and eager.replay_buffer is not None
    stored = [th.as_tensor(m.replay_buffer.actions[:40]) for m in (compiled, eager)]
    assert th.equal(stored[0][:32], stored[1][:32])  # the random warm-up
    assert th.allclose(*stored, atol=PARAMETER_ATOL)  # the policy's actions, from the same draws
    for model in (eager, compiled):
        model.set_random_seed(11)  # the buffer samples from the global generators: the same draws for both
        model.learn(10, reset_num_timesteps=False)
    start = build(cls)  # where eager was 10 gradient steps ago: the steps moved the weights
    for (name, p_eager), p_compiled, p_start in zip(
        eager.policy.named_parameters(), compiled.policy.parameters(), start.policy.parameters()
    ):
        assert th.allclose(p_eager, p_compiled, atol=PARAMETER_ATOL), name
        assert not th.equal(p_eager, p_start), name
    data = eager.replay_buffer.sample(32)
    with th.no_grad():
        q = [th.stack(m.critic(data.observations, data.actions)) for m in (eager, compiled)]
        heads = [m.actor.get_action_dist_params(data.observations)[:2] for m in (eager, compiled)]
    assert th.allclose(*q, atol=OUTPUT_ATOL * max(1.0, float(q[0].abs().max())))
    for a, b in zip(*heads):
        assert th.allclose(a, b, atol=OUTPUT_ATOL)


def test_compiled_networks_are_compiled_again_after_a_load(tmp_path) -> None:
    model = build(HMCD, compile_networks=True)
    obs = model.env.reset()
    before, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model")
    loaded = HMCD.load(tmp_path / "model", env=make_toy_env(n_uavs=3))
    assert loaded.compile_networks is True
    assert wrapped(loaded) == ["actor", "actor_target", "critic", "critic_target"]
    after, _ = loaded.predict(obs, deterministic=True)
    assert abs(before - after).max() < OUTPUT_ATOL


def test_without_a_cpp_compiler_the_networks_run_eagerly_with_a_warning(monkeypatch) -> None:
    monkeypatch.setattr(compile_module.shutil, "which", lambda name: None)
    with pytest.warns(CompileFallbackWarning, match="no C\\+\\+ compiler"):
        compiled = build(HMCD, compile_networks=True)
    eager = build(HMCD)
    assert wrapped(compiled) == []
    for p_eager, p_compiled in zip(eager.policy.parameters(), compiled.policy.parameters()):
        assert th.equal(p_eager, p_compiled)  # the same eager training, bit for bit


def test_a_failing_compile_falls_back_to_eager_once_with_a_warning(monkeypatch) -> None:
    def broken(function, **kwargs):
        def call(*args, **kw):
            raise RuntimeError("inductor is broken here")

        return call

    monkeypatch.setattr(compile_module.th, "compile", broken)
    with pytest.warns(CompileFallbackWarning, match="inductor is broken here") as record:
        compiled = build(HMCD, compile_networks=True)
    assert len(record) == 4  # one per network, at its first call
    eager = build(HMCD)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CompileFallbackWarning)
        for model in (compiled, eager):
            model.set_random_seed(11)
            model.learn(5, reset_num_timesteps=False)
    for p_eager, p_compiled in zip(eager.policy.parameters(), compiled.policy.parameters()):
        assert th.equal(p_eager, p_compiled)


def test_compile_networks_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match="compile_networks"):
        HMCD("MlpPolicy", make_toy_env(n_uavs=2), compile_networks="yes")


def test_the_plain_attention_mix_that_compile_traces_matches_the_hand_written_one() -> None:
    from sb3_hmcd.hmcd.attention_ops import _masked_attention_mix_plain, masked_attention_mix

    gen = th.Generator().manual_seed(0)
    n_groups, n_agents, batch, dim = 2, 3, 5, 4
    queries = th.randn(n_groups, n_agents * batch, dim, generator=gen, dtype=th.float64, requires_grad=True)
    actions = th.randn(batch, n_agents * dim, generator=gen, dtype=th.float64, requires_grad=True)
    mask = th.eye(n_agents, dtype=th.bool)
    outputs, gradients = [], []
    for mix in (masked_attention_mix, _masked_attention_mix_plain):
        mixed, weights = mix(queries, actions, mask)
        (mixed * th.arange(mixed.numel(), dtype=th.float64).reshape(mixed.shape)).sum().backward()
        outputs.append((mixed.detach(), weights))
        gradients.append((queries.grad.clone(), actions.grad.clone()))
        queries.grad, actions.grad = None, None
    for a, b in [*zip(*outputs), *zip(*gradients)]:
        assert th.allclose(a, b, atol=1e-12)
    assert float(outputs[0][1].view(batch, n_groups, n_agents, n_agents).diagonal(dim1=2, dim2=3).abs().max()) == 0.0
