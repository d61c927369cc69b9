"""The update rules: per-agent targets (eq. 23), isolated actor updates (eq. 25), velocity blend (eq. 29)."""

# ruff: noqa: NPY002 (SB3's buffers sample from NumPy's global generator, which these tests seed)

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger
from toy_env import SMALL, V_MAX, V_ME, V_MIN, ToyUavEnv, single_thread

from sb3_hmcd import HMCD, MADDPG, MASAC, SAL
from sb3_hmcd.common.divergence import (
    DIVERGENCE_RATIO,
    DivergenceMonitor,
    clamp_to_return_range,
    empty_return_range,
    widen_return_range,
)
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.hmcd.velocity import VelocityGuidance, blend_velocity

_single_thread = pytest.fixture(autouse=True)(single_thread)

LEARNERS = [HMCD, MASAC, MADDPG, SAL]
GUIDANCE = VelocityGuidance(action_index=1, v_min=V_MIN, v_max=V_MAX, v_me=V_ME, sigma=1.0)


def fill_terminal(
    model: MultiAgentSAC, agent_rewards: np.ndarray, n: int = 64, seed: int = 0, done: bool = True
) -> None:
    """Synthetic terminal transitions (so that y_m = r^m) with the given per-agent rewards (``done=False``:
    transitions that go on, ``y_m = r^m + gamma ...``)."""
    rng = np.random.default_rng(seed)
    buffer = model.replay_buffer
    assert buffer is not None
    obs_dim, act_dim = model.observation_space.shape[0], model.action_space.shape[0]  # type: ignore[index]
    for _ in range(n):
        obs = rng.uniform(-1, 1, (1, obs_dim)).astype(np.float32)
        act = rng.uniform(-1, 1, (1, act_dim)).astype(np.float32)
        buffer.add(
            obs, obs, act, np.array([agent_rewards.mean()]), np.array([done]), [{"agent_rewards": agent_rewards}]
        )


def make(cls: type[MultiAgentSAC], n_uavs: int = 2, **kwargs) -> MultiAgentSAC:
    params = {**SMALL, "batch_size": 32, "seed": 0, **kwargs}
    model = cls("MlpPolicy", ToyUavEnv(n_uavs=n_uavs), **params)
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def critic_values_after_training(model: MultiAgentSAC) -> list[th.Tensor]:
    """300 gradient steps on the filled buffer, then every critic's ``Q`` on the buffer's transitions."""
    model.train(gradient_steps=300, batch_size=32)
    buffer = model.replay_buffer
    assert buffer is not None
    obs = th.as_tensor(buffer.observations[: buffer.pos, 0])
    actions = th.as_tensor(buffer.actions[: buffer.pos, 0])
    with th.no_grad():
        return list(model.critic(obs, actions))


@pytest.mark.parametrize("cls", LEARNERS)
def test_each_critic_learns_its_own_agents_reward(cls: type[MultiAgentSAC]) -> None:
    """Only agent 0 is rewarded: Q_0 goes to the reward, Q_1 to 0 (terminal transitions)."""
    model = make(cls, learning_rate=3e-3)
    fill_terminal(model, np.array([1.0, 0.0]))
    for q in critic_values_after_training(model):
        assert abs(float(q[:, 0].mean()) - 1.0) < 0.1
        assert abs(float(q[:, 1].mean())) < 0.1


def test_team_credit_gives_every_critic_the_team_reward() -> None:
    """reward_credit="team": only agent 0 is rewarded (1.0), and both Q_0 and Q_1 go to the team mean 0.5."""
    model = make(HMCD, learning_rate=3e-3, reward_credit="team")
    fill_terminal(model, np.array([1.0, 0.0]))
    for q in critic_values_after_training(model):
        np.testing.assert_allclose(q.mean(dim=0).numpy(), [0.5, 0.5], atol=0.1)


def test_logged_critic_loss_is_against_each_agents_reward() -> None:
    """With a frozen learner (lr = 0) the logged per-agent loss is 1/2 sum_j E[(Q_mj - r^m)^2]."""
    model = make(MASAC, n_uavs=3, learning_rate=0.0)
    rewards = np.array([1.0, -2.0, 0.5])
    fill_terminal(model, rewards, n=1)  # one transition: every minibatch is that transition
    model.train(gradient_steps=1, batch_size=8)
    buffer = model.replay_buffer
    assert buffer is not None
    obs, actions = th.as_tensor(buffer.observations[:1, 0]), th.as_tensor(buffer.actions[:1, 0])
    with th.no_grad():
        q = th.stack(model.critic(obs, actions))[:, 0]  # (n_critics, N)
    expected = 0.5 * ((q - th.as_tensor(rewards, dtype=th.float32)) ** 2).sum(dim=0)
    logged = model.logger.name_to_value
    for m in range(3):
        assert logged[f"train/critic_loss_uav_{m}"] == pytest.approx(float(expected[m]), rel=1e-5)
    assert logged["train/critic_loss"] == pytest.approx(float(expected.mean()), rel=1e-5)


@pytest.mark.parametrize("scale", [1.0, 0.1])
def test_reward_scale_multiplies_the_rewards_of_the_soft_targets(scale: float) -> None:
    """On terminal transitions ``y_m = c r^m``: the logged targets and the critics' fixed point are scaled."""
    model = make(HMCD, n_uavs=3, learning_rate=0.0, reward_scale=scale)
    rewards = np.array([1.0, -2.0, 0.5])
    fill_terminal(model, rewards, n=1)
    model.train(gradient_steps=1, batch_size=8)
    logged = model.logger.name_to_value
    for m in range(3):
        assert logged[f"train/target_q_uav_{m}"] == pytest.approx(scale * rewards[m], rel=1e-6)
    with pytest.raises(ValueError, match="reward_scale"):
        make(HMCD, reward_scale=0.0)


@pytest.mark.parametrize("cls", [MASAC, MADDPG, SAL])
def test_changing_one_agents_reward_leaves_the_other_actors_alone(cls: type[MultiAgentSAC]) -> None:
    """
    Same learner, same minibatches, agent 0's reward changed: after an update, agent 0's critic and
    actor differ while agent 1's are bit-identical (no shared parameters in these learners).
    """
    first = make(cls)
    fill_terminal(first, np.array([0.0, 0.0]))
    second = copy.deepcopy(first)
    buffer = second.replay_buffer
    assert buffer is not None
    buffer.agent_rewards[:, :, 0] = 5.0
    for model in (first, second):
        np.random.seed(0)
        th.manual_seed(0)
        model.train(gradient_steps=3, batch_size=32)
    for (name, p1), p2 in zip(first.actor.named_parameters(), second.actor.parameters()):
        assert th.equal(p1[1], p2[1]), name
        assert not th.equal(p1[0], p2[0]), name


def test_per_agent_entropy_coefficients_are_tuned_separately() -> None:
    model = make(HMCD, n_uavs=3, ent_coef="auto_0.5", target_entropy=-1.0)
    fill_terminal(model, np.array([1.0, 0.0, -1.0]))
    with th.no_grad():  # make agent 2's policy much narrower than the others'
        model.actor.log_std[0].bias[2] -= 3.0
    model.train(gradient_steps=20, batch_size=32)
    assert model.log_ent_coef is not None and model.log_ent_coef.shape == (3,)
    coefficients = model.log_ent_coef.exp().detach().numpy()
    assert coefficients[2] > coefficients[0] and coefficients[2] > coefficients[1]
    logged = model.logger.name_to_value
    assert {f"train/ent_coef_uav_{m}" for m in range(3)} <= set(logged)
    assert "train/ent_coef_loss_uav_2" in logged
    assert model.target_entropy == -1.0


def test_auto_target_entropy_is_per_agent() -> None:
    model = make(MASAC, n_uavs=3, ent_coef="auto")
    assert model.target_entropy == -4.0
    assert model.ent_coef_optimizer is not None


# ------------------------------------------------------------------ eq. 29


def test_blend_with_zeta_zero_flies_the_clipped_guidance_speed() -> None:
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 8)).astype(np.float32)
    blended, speed = blend_velocity(actions, 0.0, GUIDANCE, 2, 4, rng=np.random.default_rng(3))
    expected = np.clip(V_ME + 1.0 * np.random.default_rng(3).standard_normal((5, 2)), V_MIN, V_MAX)
    np.testing.assert_allclose(speed, expected)
    np.testing.assert_allclose(
        blended.reshape(5, 2, 4)[..., 1], 2 * (expected - V_MIN) / (V_MAX - V_MIN) - 1, rtol=1e-6
    )
    # the other components are untouched, the input is not modified
    np.testing.assert_array_equal(
        np.delete(blended.reshape(5, 2, 4), 1, axis=2), np.delete(actions.reshape(5, 2, 4), 1, axis=2)
    )
    assert blended is not actions and blended.dtype == actions.dtype


def test_blend_with_zeta_one_flies_the_policy_speed() -> None:
    actions = np.random.default_rng(1).uniform(-1, 1, (4, 12)).astype(np.float32)
    blended, speed = blend_velocity(actions, 1.0, GUIDANCE, 3, 4)
    np.testing.assert_allclose(blended, actions, atol=1e-6)
    np.testing.assert_allclose(speed, GUIDANCE.speed_from_action(actions.reshape(4, 3, 4)[..., 1]), rtol=1e-6)


@pytest.mark.parametrize("zeta", [0.0, 0.3, 0.7, 1.0])
def test_blend_stays_within_the_speed_limits(zeta: float) -> None:
    guidance = VelocityGuidance(action_index=1, v_min=2.0, v_max=12.0, v_me=11.5, sigma=5.0)
    actions = np.random.default_rng(2).choice([-1.0, 1.0], (500, 8)).astype(np.float32)
    blended, speed = blend_velocity(actions, zeta, guidance, 2, 4, rng=np.random.default_rng(0))
    assert speed.min() >= 2.0 and speed.max() <= 12.0
    assert np.abs(blended).max() <= 1.0
    np.testing.assert_allclose(guidance.speed_from_action(blended.reshape(500, 2, 4)[..., 1]), speed, rtol=1e-5)


def test_blend_rejects_zeta_outside_unit_interval() -> None:
    with pytest.raises(ValueError, match="zeta"):
        blend_velocity(np.zeros((1, 4)), 1.5, GUIDANCE, 1, 4)


@pytest.mark.parametrize("progress_remaining", [1.0, 0.0])
def test_rollout_stores_the_blended_action_the_env_flies(progress_remaining: float) -> None:
    """HMCD's rollout: the buffer holds the blended action, and the env flies exactly that speed."""
    guidance = {"action_index": 1, "v_min": V_MIN, "v_max": V_MAX, "v_me": V_ME, "sigma": 0.0}
    model = make(HMCD, velocity_guidance=guidance, learning_starts=0)
    model._setup_learn(10)
    model._current_progress_remaining = progress_remaining
    th.manual_seed(0)
    action, buffer_action = model._sample_action(0, None, 1)
    speeds = GUIDANCE.speed_from_action(buffer_action.reshape(2, 4)[:, 1])
    if progress_remaining == 1.0:  # zeta = 0: pure guidance (sigma = 0: exactly v_me)
        np.testing.assert_allclose(speeds, V_ME, rtol=1e-6)
    else:  # zeta = 1: the policy's own sample, as without the transition
        th.manual_seed(0)
        policy_action, _ = model.predict(model._last_obs, deterministic=False)  # type: ignore[arg-type]
        np.testing.assert_allclose(buffer_action, model.policy.scale_action(policy_action), atol=1e-6)
    np.testing.assert_allclose(action, model.policy.unscale_action(buffer_action))
    env = model.get_env()
    assert env is not None
    env.step(action)
    np.testing.assert_allclose(env.get_attr("last_speeds")[0], speeds, rtol=1e-5)


def test_learn_ramps_zeta_and_the_buffer_matches_the_flown_speeds() -> None:
    guidance = {"action_index": 1, "v_min": V_MIN, "v_max": V_MAX, "v_me": V_ME, "sigma": 0.0}
    model = make(HMCD, velocity_guidance=guidance, learning_starts=1000)  # uniform random policy speeds
    model.learn(200)
    buffer = model.replay_buffer
    assert buffer is not None
    speeds = GUIDANCE.speed_from_action(buffer.actions[:200, 0].reshape(200, 2, 4)[..., 1])
    env = model.get_env()
    assert env is not None
    np.testing.assert_allclose(env.get_attr("last_speeds")[0], speeds[-1], rtol=1e-5)
    early, late = np.abs(speeds[:20] - V_ME).mean(), np.abs(speeds[-20:] - V_ME).mean()
    assert early < 0.1 * late  # guided at first, the (random) policy's own speeds at the end
    assert model.velocity_zeta() == pytest.approx(1.0)


def reloaded(model: MultiAgentSAC, folder) -> MultiAgentSAC:  # type: ignore[no-untyped-def]
    """The model saved and loaded again, with the same replay buffer and a silent logger."""
    model.save(folder / "model")
    loaded = type(model).load(folder / "model", env=ToyUavEnv(n_uavs=2))
    loaded.replay_buffer = model.replay_buffer
    loaded.set_logger(Logger(folder=None, output_formats=[]))
    return loaded


@pytest.mark.parametrize(("cls", "reload"), [(HMCD, False), (HMCD, True), (MASAC, False), (MADDPG, False)])
def test_targets_follow_the_soft_update_of_eq_26(cls: type[MultiAgentSAC], reload: bool, tmp_path) -> None:
    """After one gradient step every target parameter is (1 - tau) old target + tau new online one."""
    model = make(cls, tau=0.3)
    fill_terminal(model, np.array([1.0, 0.0]))
    model.train(gradient_steps=2, batch_size=32)  # targets and online networks differ from here on
    if reload:
        model = reloaded(model, tmp_path)
    pairs = [(model.critic, model.critic_target)]
    if model.actor_target is not None:
        pairs.append((model.actor, model.actor_target))
    old_targets = [[p.detach().clone() for p in target.parameters()] for _, target in pairs]
    model.train(gradient_steps=1, batch_size=32)
    for (online, target), old in zip(pairs, old_targets):
        moved = 0
        for new_target, old_target, new_online in zip(target.parameters(), old, online.parameters()):
            th.testing.assert_close(new_target, 0.7 * old_target + 0.3 * new_online)
            moved += not th.equal(new_target, old_target)
        # With 2 agents each attends to the only other one (weight 1): W_q and W_k get no gradient
        # and stay equal to their targets; every other parameter moves.
        assert moved >= len(old) - 2


@pytest.mark.parametrize("reload", [False, True])
def test_critics_are_frozen_for_the_actor_loss_only(reload: bool, tmp_path) -> None:
    """Eq. 25 evaluates the critics without gradients for their weights; afterwards they train again."""
    model = make(HMCD)
    fill_terminal(model, np.array([1.0, 0.0]))
    if reload:
        model = reloaded(model, tmp_path)
    seen: list[tuple[bool, set[bool]]] = []
    forward = model.critic.forward

    def recording_forward(obs, actions, own_actions=None):  # type: ignore[no-untyped-def]
        seen.append((own_actions is not None, {p.requires_grad for p in model.critic.parameters()}))
        return forward(obs, actions, own_actions)

    model.critic.forward = recording_forward  # type: ignore[method-assign]
    model.train(gradient_steps=2, batch_size=32)
    assert seen == [(False, {True}), (True, {False})] * 2
    assert all(p.requires_grad for p in model.critic.parameters())


def test_the_divergence_monitor_bounds_q_by_the_largest_discounted_return() -> None:
    """``|Q| (1 - gamma) / (max|r| + max|alpha log pi|)``: 0.5 for Q = 5 with |r| <= 0.8, |bonus| <= 0.2 and
    gamma = 0.9; the bounds only grow; one warning, naming the agents past the threshold."""
    monitor = DivergenceMonitor(gamma=0.9)
    ratio = monitor.update(np.array([0.8, 0.8]), np.array([0.2, 0.2]), np.array([5.0, -5.0]))
    np.testing.assert_allclose(ratio, [0.5, 0.5])
    np.testing.assert_allclose(monitor.update(np.array([0.1, 2.0]), None, np.array([5.0, 5.0])), [0.5, 0.25])
    with pytest.warns(RuntimeWarning, match=r"agent\(s\) \[1\] have diverged"):
        monitor.update(np.zeros(2), None, np.array([5.0, -100.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        monitor.update(np.zeros(2), None, np.array([5.0, -1000.0]))  # warned once already
    assert DivergenceMonitor(gamma=1.0).update(np.ones(1), None, np.array([1e9]))[0] == 0.0


@pytest.mark.parametrize("cls", LEARNERS)
def test_a_diverged_critic_is_logged_and_warned_about(cls: type[MultiAgentSAC]) -> None:
    """At the fixed point of terminal transitions Q = r, so the ratio is 1 - gamma; a critic pushed 10^4 away
    from every return its rewards allow is flagged by ``train/q_bound_ratio`` and a warning."""
    model = make(cls, learning_rate=3e-3)
    fill_terminal(model, np.array([1.0, -0.5]))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        critic_values_after_training(model)
    assert model.logger.name_to_value["train/q_bound_ratio"] < 0.5
    with th.no_grad():
        for parameter in model.critic.parameters():
            parameter.add_(10.0)  # every weight and bias: the critic's values leave the return's range
    with pytest.warns(RuntimeWarning, match="have diverged"):
        model.train(gradient_steps=1, batch_size=32)
    assert model.logger.name_to_value["train/q_bound_ratio"] > DIVERGENCE_RATIO


def test_the_return_range_holds_every_discounted_soft_return_of_its_rewards() -> None:
    """Rewards in [-1, 2] and bonuses up to 0.5 at gamma = 0.9: [-15, 25]; rewards in [1, 2] without bonus:
    [1, 20] (an episode may end after one slot). Random returns of 1-200 slots stay inside, and constant
    extreme rewards over a long episode come within 1% of the ends."""
    rng = np.random.default_rng(0)
    return_range = empty_return_range(2)
    widen_return_range(return_range, th.tensor([[-1.0, 1.0], [2.0, 2.0]]), th.tensor([[0.5, 0.0], [-0.2, 0.0]]))
    widen_return_range(return_range, th.tensor([[0.0, 1.5]]), None)  # inside: nothing changes
    th.testing.assert_close(return_range, th.tensor([[-1.0, 1.0], [2.0, 2.0], [0.5, 0.0]]))
    huge = th.tensor([[-1e9, -1e9], [1e9, 1e9]])
    th.testing.assert_close(clamp_to_return_range(huge, return_range, 0.9), th.tensor([[-15.0, 1.0], [25.0, 20.0]]))
    for agent, (low, high) in enumerate([(-15.0, 25.0), (1.0, 20.0)]):
        r_low, r_high, bonus = return_range[:, agent].tolist()
        returns = []
        for _ in range(2000):
            n = int(rng.integers(1, 200))
            rewards = rng.uniform(r_low, r_high, n) + rng.uniform(-bonus, bonus, n)
            returns.append(float(np.sum(rewards * 0.9 ** np.arange(n))))
        assert low <= min(returns) and max(returns) <= high
        extremes = [np.sum(r * 0.9 ** np.arange(200)) for r in (r_low - bonus, r_high + bonus)]
        assert min(extremes[0], r_low - bonus) == pytest.approx(low, rel=0.01)
        assert extremes[1] == pytest.approx(high, rel=0.01)


@pytest.mark.parametrize("cls", LEARNERS)
def test_clipping_changes_nothing_while_the_targets_are_in_range(cls: type[MultiAgentSAC]) -> None:
    """Terminal transitions (y_m = r^m, inside the range, one of them positive): with ``clip_target_q`` no
    target is clipped and training is the unclipped update to the last bit."""
    models = []
    for clip in (False, True):  # one after the other: construction seeds the global generators
        model = make(cls, learning_rate=3e-3, clip_target_q=clip)
        fill_terminal(model, np.array([1.0, -0.5]))
        model.train(gradient_steps=20, batch_size=32)
        models.append(model)
    assert models[1].logger.name_to_value["train/target_clipped_fraction"] == 0.0
    for plain, clipped in zip(models[0].critic.parameters(), models[1].critic.parameters()):
        assert th.equal(plain, clipped)


@pytest.mark.parametrize("reload", [False, True])
def test_a_diverged_target_critic_is_clamped_to_the_return_range(reload: bool, tmp_path) -> None:
    """MADDPG (no entropy bonus) on one transition that goes on, with rewards 1 and -2 at gamma = 0.9: the
    returns lie in [1, 10] and [-20, -2]. A target critic pushed far above them gives targets clamped to 10
    and -2 (and, saved and loaded, the model keeps its range); without the clamp they follow the critic."""
    targets = {}
    for clip in (False, True):
        model = make(MADDPG, learning_rate=0.0, clip_target_q=clip)
        fill_terminal(model, np.array([1.0, -2.0]), n=1, done=False)
        model.train(gradient_steps=1, batch_size=8)
        if reload:
            model = reloaded(model, tmp_path)
        with th.no_grad():
            for parameter in model.critic_target.parameters():
                parameter.add_(10.0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the divergence warning of the pushed critic
            model.train(gradient_steps=1, batch_size=8)
        logged = model.logger.name_to_value
        targets[clip] = [logged[f"train/target_q_uav_{m}"] for m in range(2)]
    assert targets[True] == pytest.approx([10.0, -2.0], rel=1e-6)
    assert logged["train/target_clipped_fraction"] == 1.0
    assert min(targets[False]) > 100.0


def test_clip_target_q_rejects_what_has_no_return_range() -> None:
    with pytest.raises(ValueError, match=r"clip_target_q.*gamma"):
        make(HMCD, clip_target_q=True, gamma=1.0)
    with pytest.raises(ValueError, match="clip_target_q"):
        make(HMCD, clip_target_q="yes")


@pytest.mark.parametrize("cls", LEARNERS)
@pytest.mark.parametrize("reload", [False, True])
def test_actors_wait_for_actor_learning_starts_while_the_critics_learn(
    cls: type[MultiAgentSAC], reload: bool, tmp_path
) -> None:
    """``actor_learning_starts=3``: gradient steps 0-2 leave every actor weight (and a zeroed mean layer) as it
    was while the critics move; step 3 is the actors' first update. The count runs over the whole run, so a
    reloaded model and split ``train`` calls keep it."""
    model = make(cls, actor_learning_starts=3, policy_kwargs={"zero_action_init": True})
    fill_terminal(model, np.array([1.0, 0.5]))
    actor_before = [p.detach().clone() for p in model.actor.parameters()]
    critic_before = [p.detach().clone() for p in model.critic.parameters()]
    model.train(gradient_steps=2, batch_size=32)
    if reload:
        model = reloaded(model, tmp_path)
    model.train(gradient_steps=1, batch_size=32)
    assert all(th.equal(p, q) for p, q in zip(model.actor.parameters(), actor_before))
    assert not model.actor.mean_head().weight.any()
    assert not all(th.equal(p, q) for p, q in zip(model.critic.parameters(), critic_before))
    model.train(gradient_steps=1, batch_size=32)
    assert model.actor.mean_head().weight.any()


@pytest.mark.parametrize("value", [-1, 2.5, True, "10"])
def test_actor_learning_starts_must_be_a_count(value: object) -> None:
    with pytest.raises(ValueError, match="actor_learning_starts"):
        make(MASAC, actor_learning_starts=value)
