"""Batched per-agent actors and critics: equivalence to per-agent networks, equivariance, isolation."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from toy_env import single_thread

from sb3_hmcd.common.critics import CentralisedCritic, MultiAgentCritic
from sb3_hmcd.common.layout import AgentLayout
from sb3_hmcd.common.policies import MultiAgentPolicy
from sb3_hmcd.common.torch_layers import BatchedLinear
from sb3_hmcd.hmcd import AttentionCritic, HMCDPolicy
from sb3_hmcd.maddpg import MADDPGPolicy, MultiAgentDeterministicActor
from sb3_hmcd.sal import LocalCritic, SALPolicy

_single_thread = pytest.fixture(autouse=True)(single_thread)

#: Critic name -> the policy that builds it.
POLICIES: dict[str, type[MultiAgentPolicy]] = {"attention": HMCDPolicy, "mlp": MultiAgentPolicy, "local": SALPolicy}


def make_policy(n_agents: int, critic: str = "mlp", deterministic_actor: bool = False, **kwargs) -> MultiAgentPolicy:
    """A policy with ``critic``'s critics and, with ``deterministic_actor``, MADDPG's actors."""
    obs_space = spaces.Box(-1.0, 1.0, (3 * n_agents + 4,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (4 * n_agents,), np.float32)
    kwargs.setdefault("net_arch", [16, 16])
    policy_class = POLICIES[critic]
    if deterministic_actor:  # MADDPG's actors with this critic
        policy_class = type("DeterministicPolicy", (MADDPGPolicy, policy_class), {})
    layout = AgentLayout(n_agents, 4, 3 * n_agents + 4, per_agent_obs=3, shared_obs=4)
    return policy_class(obs_space, act_space, lambda _: 1e-3, layout=layout, **kwargs)


def batch(n_agents: int, size: int = 7, seed: int = 0) -> tuple[th.Tensor, th.Tensor]:
    gen = th.Generator().manual_seed(seed)
    obs = th.rand(size, 3 * n_agents + 4, generator=gen) * 2 - 1
    actions = th.rand(size, 4 * n_agents, generator=gen) * 2 - 1
    return obs, actions


def permute_agents(obs: th.Tensor, actions: th.Tensor, perm: list[int]) -> tuple[th.Tensor, th.Tensor]:
    """New agent j is old agent perm[j], in the state blocks and in the joint action."""
    n_agents = len(perm)
    blocks = obs[:, : 3 * n_agents].reshape(-1, n_agents, 3)[:, perm].reshape(-1, 3 * n_agents)
    return th.cat([blocks, obs[:, 3 * n_agents :]], dim=1), actions.reshape(-1, n_agents, 4)[:, perm].reshape(
        -1, 4 * n_agents
    )


def test_batched_linear_matches_independent_layers() -> None:
    layer = BatchedLinear(3, 5, 4)
    x = th.randn(3, 6, 5)
    expected = th.stack([x[k] @ layer.weight[k] + layer.bias[k] for k in range(3)])
    th.testing.assert_close(layer(x), expected)


def test_actor_is_one_mlp_per_agent() -> None:
    n_agents = 3
    actor = make_policy(n_agents).actor
    obs, _ = batch(n_agents)
    with th.no_grad():
        actions = actor(obs, deterministic=True)
        for m in range(n_agents):
            hidden = obs
            for layer in [module for module in actor.latent_pi if isinstance(module, BatchedLinear)]:
                hidden = th.relu(hidden @ layer.weight[m] + layer.bias[m])
            head = actor.mu[0]
            expected = th.tanh(hidden @ head.weight[m] + head.bias[m])
            th.testing.assert_close(actions[:, 4 * m : 4 * m + 4], expected)


def test_per_agent_log_probs_add_up_to_the_joint_one() -> None:
    n_agents = 4
    actor = make_policy(n_agents).actor
    obs, _ = batch(n_agents)
    actions, log_prob = actor.action_log_prob(obs)
    assert actions.shape == (7, 4 * n_agents) and log_prob.shape == (7, n_agents)
    mean, log_std, _ = actor.get_action_dist_params(obs)
    joint = SquashedDiagGaussianDistribution(4 * n_agents).proba_distribution(
        mean.reshape(7, -1), log_std.reshape(7, -1)
    )
    gaussian = actor.action_dist.gaussian_actions
    assert gaussian is not None
    th.testing.assert_close(log_prob.sum(dim=1), joint.log_prob(actions, gaussian.reshape(7, -1)))


@pytest.mark.parametrize("critic", ["attention", "mlp", "local"])
@pytest.mark.parametrize("deterministic_actor", [False, True])
def test_actor_loss_of_one_agent_only_moves_that_agent(critic: str, deterministic_actor: bool) -> None:
    """Eq. 25 for agent m: gradients reach agent m's actor and no other agent's."""
    n_agents, m = 3, 1
    policy = make_policy(n_agents, critic=critic, deterministic_actor=deterministic_actor)
    assert isinstance(policy.actor, MultiAgentDeterministicActor) == deterministic_actor
    obs, buffer_actions = batch(n_agents)
    actions_pi, log_prob = policy.actor.action_log_prob(obs)
    q_pi = th.stack(policy.critic(obs, buffer_actions, own_actions=actions_pi)).amin(dim=0)
    loss = -q_pi[:, m].mean()
    if log_prob is not None:
        loss = loss + 0.01 * log_prob[:, m].mean()
    loss.backward()
    for name, param in policy.actor.named_parameters():
        assert param.grad is not None, name
        others = [n for n in range(n_agents) if n != m]
        assert th.count_nonzero(param.grad[others]) == 0, name
        assert th.count_nonzero(param.grad[m]) > 0, name


def test_local_actors_see_only_their_own_block() -> None:
    n_agents = 3
    actor = make_policy(n_agents, local_observations=True, critic="local").actor
    obs, _ = batch(n_agents)
    moved = obs.clone()
    moved[:, 3:6] += 0.5  # agent 1's own block
    with th.no_grad():
        before, after = actor(obs, deterministic=True), actor(moved, deterministic=True)
    th.testing.assert_close(before[:, 0:4], after[:, 0:4])
    th.testing.assert_close(before[:, 8:12], after[:, 8:12])
    assert not th.allclose(before[:, 4:8], after[:, 4:8])


@pytest.mark.parametrize("critic_name", ["attention", "mlp", "local"])
@pytest.mark.parametrize("n_agents", [1, 2, 3])
def test_critic_shapes_and_own_action_substitution(critic_name: str, n_agents: int) -> None:
    critic = make_policy(n_agents, critic=critic_name).critic
    obs, actions = batch(n_agents)
    q = critic(obs, actions)
    assert len(q) == 2 and all(value.shape == (7, n_agents) for value in q)
    # own_actions equal to the buffer actions change nothing
    for a, b in zip(q, critic(obs, actions, own_actions=actions)):
        th.testing.assert_close(a, b)
    # Q_m(s, a_hat^(m)): agent m's block from `own`, the others from `actions`
    _, own = batch(n_agents, seed=1)
    mixed = critic(obs, actions, own_actions=own)
    for m in range(n_agents):
        a_hat = actions.clone()
        a_hat[:, 4 * m : 4 * m + 4] = own[:, 4 * m : 4 * m + 4]
        for value, reference in zip(mixed, critic(obs, a_hat)):
            th.testing.assert_close(value[:, m], reference[:, m])


def test_local_critic_ignores_other_agents() -> None:
    n_agents = 3
    critic = make_policy(n_agents, critic="local", local_observations=True).critic
    obs, actions = batch(n_agents)
    moved_obs, moved_actions = obs.clone(), actions.clone()
    moved_obs[:, 0:3] += 0.3
    moved_actions[:, 0:4] = -moved_actions[:, 0:4]
    for before, after in zip(critic(obs, actions), critic(moved_obs, moved_actions)):
        th.testing.assert_close(before[:, 1:], after[:, 1:])
        assert not th.allclose(before[:, 0], after[:, 0])


def test_attention_critic_on_local_observations_sees_other_agents_only_through_their_actions() -> None:
    """critic_observation="local": g_m encodes (o_m, a_m); another UAV's position leaves Q_m unchanged, its
    action still changes it (eq. 28's attention), and its own position changes it."""
    n_agents = 3
    critic = make_policy(n_agents, critic="attention", critic_observation="local").critic
    assert isinstance(critic, AttentionCritic) and critic.g[0].weight.shape[1] == 3 + 4 + 4  # own, users, a_m
    obs, actions = batch(n_agents)
    moved = obs.clone()
    moved[:, 0:3] += 0.3  # agent 0's position
    turned = actions.clone()
    turned[:, 0:4] = -turned[:, 0:4]  # agent 0's action
    for before, after_move, after_turn in zip(critic(obs, actions), critic(moved, actions), critic(obs, turned)):
        th.testing.assert_close(before[:, 1:], after_move[:, 1:])
        assert not th.allclose(before[:, 0], after_move[:, 0])
        assert not th.allclose(before[:, 1:], after_turn[:, 1:])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"critic_observation": "own"}, "critic_observation"),
        ({"critic_observation": "local", "attention": False}, "attention"),
    ],
)
def test_bad_critic_observation_raises(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_policy(2, critic="attention", **kwargs)


def tie_agents(critic: AttentionCritic) -> None:
    """Give every agent of each twin the same g and f; g's state weights treat the others alike."""
    n_agents, n_critics = critic.n_agents, critic.n_critics
    state_dim = 3 * n_agents
    with th.no_grad():
        for c in range(n_critics):
            ref = c * n_agents
            g = critic.g[0].weight
            own_rows = g[ref, 0:3].clone()
            other_rows = g[ref, 3:6].clone() if n_agents > 1 else None
            for m in range(n_agents):
                k = c * n_agents + m
                for n in range(n_agents):
                    g[k, 3 * n : 3 * n + 3] = own_rows if n == m else other_rows
                g[k, state_dim:] = g[ref, state_dim:]
                for module in critic.modules():
                    if isinstance(module, BatchedLinear) and module.n_members == critic.n_members:
                        if module is not critic.g[0]:
                            module.weight[k] = module.weight[ref]
                        if module.bias is not None:
                            module.bias[k] = module.bias[ref]


@pytest.mark.parametrize("n_agents", [2, 3, 5])
def test_attention_critic_is_permutation_equivariant(n_agents: int) -> None:
    critic = make_policy(n_agents, critic="attention", attention_dim=8).critic
    assert isinstance(critic, AttentionCritic)
    tie_agents(critic)
    obs, actions = batch(n_agents, size=11)
    perm = list(np.random.default_rng(n_agents).permutation(n_agents))
    if perm == sorted(perm):
        perm = perm[1:] + perm[:1]
    perm_obs, perm_actions = permute_agents(obs, actions, perm)
    with th.no_grad():
        for q, q_perm in zip(critic(obs, actions), critic(perm_obs, perm_actions)):
            th.testing.assert_close(q_perm, q[:, perm], rtol=1e-5, atol=1e-6)
            assert not th.allclose(q_perm, q)  # the check is not vacuous


def test_attention_critic_single_agent() -> None:
    critic = make_policy(1, critic="attention").critic
    assert isinstance(critic, AttentionCritic)
    obs, actions = batch(1)
    q1, q2 = critic(obs, actions)
    assert q1.shape == (7, 1) and th.isfinite(q1).all() and th.isfinite(q2).all()
    assert critic.attention_entropy() is None and critic.log_values() == {}
    (q1.sum() + q2.sum()).backward()
    assert critic.g[0].weight.grad is not None


def test_attention_critic_two_agents_attend_to_each_other() -> None:
    critic = make_policy(2, critic="attention", attention_dim=8).critic
    assert isinstance(critic, AttentionCritic)
    obs, actions = batch(2)
    critic(obs, actions)
    weights = critic.latest_attention
    assert weights is not None and weights.shape == (2, 7, 2, 2)
    expected = th.tensor([[0.0, 1.0], [1.0, 0.0]]).expand_as(weights)
    th.testing.assert_close(weights, expected)
    entropy = critic.attention_entropy()
    assert entropy is not None and abs(float(entropy)) < 1e-6
    assert critic.log_values() == {"attention_entropy": entropy}


def test_attention_query_depends_on_own_action_keys_on_others() -> None:
    """Changing agent 0's action moves Q_1 only through the key/value path (and Q_0 through g)."""
    critic = make_policy(3, critic="attention", attention_dim=8).critic
    obs, actions = batch(3)
    other = actions.clone()
    other[:, 0:4] = -other[:, 0:4]
    with th.no_grad():
        critic.value.weight.zero_()
        critic.key.weight.zero_()
        q_a = critic(obs, actions)
        q_b = critic(obs, other)
    # With zero values, the other agents' actions cannot reach Q_1 and Q_2.
    for a, b in zip(q_a, q_b):
        th.testing.assert_close(a[:, 1:], b[:, 1:])
        assert not th.allclose(a[:, 0], b[:, 0])


def test_each_policy_chooses_its_critic() -> None:
    expected = {"attention": AttentionCritic, "mlp": CentralisedCritic, "local": LocalCritic}
    for name, critic_class in expected.items():
        policy = make_policy(2, critic=name)
        assert isinstance(policy.critic, critic_class) and isinstance(policy.critic, MultiAgentCritic)
        assert isinstance(policy.critic_target, critic_class)
        if name != "attention":
            policy.critic(*batch(2))
            assert policy.critic.log_values() == {}  # only the attention critic logs extra values
    assert isinstance(make_policy(2, critic="attention", attention=False).critic, CentralisedCritic)


def test_policy_takes_the_layout_as_one_object() -> None:
    policy = make_policy(3, critic="local", local_observations=True)
    assert policy.n_agents == 3 and policy._get_constructor_parameters()["layout"] == policy.layout
    assert policy.local_obs_indices()[1] == [3, 4, 5, 9, 10, 11, 12]
    with pytest.raises(ValueError, match="layout"):
        MultiAgentPolicy(
            spaces.Box(-1.0, 1.0, (13,), np.float32),
            spaces.Box(-1.0, 1.0, (12,), np.float32),
            lambda _: 1e-3,
            layout=AgentLayout(2, 4, 10),
        )
