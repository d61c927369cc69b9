"""What a Stable-Baselines3 user expects of every algorithm here, on the toy environment."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from toy_env import SMALL, ToyUavEnv, make_toy_env, single_thread

from sb3_hmcd import HMCD, MADDPG, MASAC, SAL, RandomAgent
from sb3_hmcd.common.policies import MultiAgentPolicy
from sb3_hmcd.common.torch_layers import BatchedLinear
from sb3_hmcd.hmcd import HMCDPolicy
from sb3_hmcd.maddpg import MADDPGPolicy
from sb3_hmcd.sal import SALPolicy

_single_thread = pytest.fixture(autouse=True)(single_thread)

#: (class, extra keywords): every algorithm and ablation.
VARIANTS: list[tuple[type, dict[str, Any]]] = [
    (HMCD, {}),
    (HMCD, {"attention": False}),
    (HMCD, {"velocity_transition": False}),
    (HMCD, {"ent_coef": "auto", "target_actor": False}),
    (HMCD, {"actor_observation": "local"}),
    (HMCD, {"policy_kwargs": {"net_arch": [32, 32], "critic_observation": "local"}}),
    (MASAC, {}),
    (MADDPG, {}),
    (SAL, {}),
    (RandomAgent, {}),
]
IDS = [
    *("hmcd", "hmcd-no-attention", "hmcd-no-velocity", "hmcd-auto-alpha", "hmcd-local-actors", "hmcd-local-critics"),
    *("masac", "maddpg", "sal", "random"),
]
LEARNERS = [HMCD, MASAC, MADDPG, SAL]


def build(cls: type, env: Any = None, **kwargs: Any) -> Any:
    params = {} if cls is RandomAgent else dict(SMALL)
    params.update(kwargs)
    return cls("MlpPolicy", ToyUavEnv(n_uavs=3) if env is None else env, seed=0, **params)


@pytest.mark.parametrize(("cls", "kwargs"), VARIANTS, ids=IDS)
def test_learn_predict_save_load(cls: type, kwargs: dict[str, Any], tmp_path) -> None:
    model = build(cls, **kwargs)
    model.learn(60)
    assert model.num_timesteps == 60
    env = ToyUavEnv(n_uavs=3)
    obs, _ = env.reset(seed=1)
    batch_obs = np.stack([obs, env.observation_space.sample()])
    action, _ = model.predict(obs, deterministic=True)
    actions, _ = model.predict(batch_obs, deterministic=False)
    assert action.shape == (12,) and actions.shape == (2, 12)
    assert env.action_space.contains(action.astype(np.float32))
    assert np.abs(actions).max() <= 1.0

    model.save(tmp_path / "model")
    loaded = cls.load(tmp_path / "model", device="cpu")
    if cls is RandomAgent:  # random by design: same generator state, same actions
        th.manual_seed(3)
        expected, _ = model.predict(batch_obs)
        th.manual_seed(3)
        np.testing.assert_array_equal(loaded.predict(batch_obs)[0], expected)
        return
    np.testing.assert_array_equal(
        loaded.predict(batch_obs, deterministic=True)[0], model.predict(batch_obs, deterministic=True)[0]
    )
    for (name, p1), p2 in zip(model.policy.state_dict().items(), loaded.policy.state_dict().values()):
        assert th.equal(p1, p2), name
    assert loaded.n_agents == 3 and loaded.observation_layout == {"per_agent": 3, "shared": 4}
    assert type(loaded.critic) is type(model.critic)
    # training resumes, with the replay buffer saved alongside
    model.save_replay_buffer(tmp_path / "buffer")
    loaded.set_env(ToyUavEnv(n_uavs=3))
    loaded.load_replay_buffer(tmp_path / "buffer")
    loaded.learn(20, reset_num_timesteps=False)
    assert loaded.num_timesteps == 80


@pytest.mark.parametrize(("cls", "kwargs"), VARIANTS, ids=IDS)
def test_same_seed_same_parameters(cls: type, kwargs: dict[str, Any]) -> None:
    # One after the other: SB3 seeds the global generators when a model is built.
    first = build(cls, **kwargs).learn(50)
    second = build(cls, **kwargs).learn(50)
    for (name, p1), p2 in zip(first.policy.state_dict().items(), second.policy.state_dict().values()):
        assert th.equal(p1, p2), name
    if cls is not RandomAgent:
        np.testing.assert_array_equal(first.replay_buffer.actions, second.replay_buffer.actions)


@pytest.mark.parametrize("cls", LEARNERS)
def test_vectorised_envs(cls: type) -> None:
    env = make_vec_env(make_toy_env, n_envs=2, env_kwargs={"n_uavs": 2}, vec_env_cls=DummyVecEnv)
    model = build(cls, env=env)
    model.learn(40)
    assert model.num_timesteps == 40 and model.replay_buffer.n_envs == 2
    assert model.replay_buffer.agent_rewards[:20].std(axis=1).max() > 0  # both envs' rows filled


def test_subproc_vec_env() -> None:
    env = make_vec_env(make_toy_env, n_envs=2, env_kwargs={"n_uavs": 2}, vec_env_cls=SubprocVecEnv)
    try:
        model = build(HMCD, env=env)  # layout and velocity guidance read through get_attr
        assert model.n_agents == 2 and model.velocity_guidance["v_me"] == pytest.approx(10.21)
        model.learn(40)
        assert model.num_timesteps == 40
    finally:
        env.close()


@pytest.mark.parametrize("cls", [*LEARNERS, RandomAgent])
def test_tensorboard_run_name_and_logged_metrics(cls: type, tmp_path) -> None:
    model = build(cls, tensorboard_log=str(tmp_path))
    model.learn(40)
    assert (tmp_path / f"{cls.__name__}_1").is_dir()
    if cls is RandomAgent:
        return
    model.train(gradient_steps=2, batch_size=16)
    logged = model.logger.name_to_value
    for key in ("critic_loss", "actor_loss"):
        assert f"train/{key}" in logged
        assert {f"train/{key}_uav_{m}" for m in range(3)} <= set(logged)
    assert ("train/ent_coef_uav_2" in logged) == (cls is not MADDPG)
    assert ("train/attention_entropy" in logged) == (cls is HMCD)
    if cls is HMCD:
        assert 0.0 <= logged["train/attention_entropy"] <= np.log(2) + 1e-6


def test_policy_aliases_and_structure() -> None:
    policies = {cls.__name__: cls.policy_aliases["MlpPolicy"] for cls in LEARNERS}
    assert policies == {"HMCD": HMCDPolicy, "MASAC": MultiAgentPolicy, "MADDPG": MADDPGPolicy, "SAL": SALPolicy}
    assert RandomAgent.policy_aliases["MlpPolicy"].__name__ == "RandomPolicy"
    critics = {cls.__name__: type(build(cls).critic).__name__ for cls in LEARNERS}
    assert critics == {
        "HMCD": "AttentionCritic",
        "MASAC": "CentralisedCritic",
        "MADDPG": "CentralisedCritic",
        "SAL": "LocalCritic",
    }
    maddpg = build(MADDPG)
    assert maddpg.critic.n_critics == 1 and maddpg.actor_target is not None
    assert maddpg.action_noise is not None and float(maddpg.action_noise._sigma[0]) == pytest.approx(0.01)
    assert build(SAL).actor_target is None and build(HMCD).actor_target is not None


def test_local_actors_keep_the_centralised_critic() -> None:
    model = build(HMCD, actor_observation="local")
    assert type(model.critic).__name__ == "AttentionCritic" and model.local_observations
    obs = ToyUavEnv(n_uavs=3).observation_space.sample()[None]
    moved = obs.copy()
    moved[0, 3:6] += 0.5  # UAV 1's own position
    before, _ = model.predict(obs, deterministic=True)
    after, _ = model.predict(moved, deterministic=True)
    np.testing.assert_array_equal(before[0, :4], after[0, :4])  # UAV 0's actor does not see it
    assert not np.array_equal(before[0, 4:8], after[0, 4:8])
    assert build(HMCD).actor_observation == "global" and build(SAL).actor_observation == "local"


def test_paper_defaults() -> None:
    model = build(HMCD, batch_size=256, policy_kwargs=None, learning_starts=100)
    assert (model.learning_rate, model.gamma, model.tau, model.batch_size) == (7e-4, 0.90, 0.005, 256)
    np.testing.assert_allclose(model.ent_coef_tensor.numpy(), 0.01)
    assert model.velocity_transition and model.attention and model.target_actor


def test_explicit_layout_without_env_attributes() -> None:
    env = ToyUavEnv(n_uavs=2, expose_attributes=False)
    guidance = {"action_index": 1, "v_min": 0.0, "v_max": 20.0, "v_me": 10.0, "sigma": 1.0}
    model = build(HMCD, env=env, n_agents=2, velocity_guidance=guidance)
    model.learn(30)
    sal = build(SAL, env=ToyUavEnv(n_uavs=2, expose_attributes=False), observation_layout={"per_agent": 3, "shared": 4})
    assert sal.layout.local_obs_dim == 7
    # without attributes, agents follow from the joint action (4 per agent)
    assert build(MASAC, env=ToyUavEnv(n_uavs=5, expose_attributes=False)).n_agents == 5


@pytest.mark.parametrize(
    ("cls", "kwargs", "match"),
    [
        (MASAC, {"ent_coef": -0.1}, "ent_coef"),
        (MASAC, {"ent_coef": "automatic"}, "ent_coef"),
        (MASAC, {"ent_coef": "auto_-1"}, "ent_coef"),
        (MASAC, {"tau": 1.5}, "tau"),
        (MASAC, {"gamma": -0.1}, "gamma"),
        (MASAC, {"n_agents": 5}, "n_agents"),
        (MASAC, {"n_agents": 0}, "n_agents"),
        (MASAC, {"agent_action_dim": 5}, "agent_action_dim"),
        (MASAC, {"observation_layout": {"per_agent": 2, "shared": 4}}, "observation_layout"),
        (
            HMCD,
            {"velocity_guidance": {"action_index": 4, "v_min": 0, "v_max": 1, "v_me": 0.5, "sigma": 0}},
            "action_index",
        ),
        (
            HMCD,
            {"velocity_guidance": {"action_index": 1, "v_min": 3, "v_max": 1, "v_me": 0.5, "sigma": 0}},
            "v_min < v_max",
        ),
        (HMCD, {"velocity_transition_fraction": 0.0}, "velocity_transition_fraction"),
        (HMCD, {"policy_kwargs": {"attention_dim": 0}}, "attention_dim"),
        (HMCD, {"policy_kwargs": {"attention": False}}, "attention"),
        (HMCD, {"policy_kwargs": {"local_observations": True}}, "local_observations"),
        (HMCD, {"actor_observation": "own"}, "actor_observation"),
        (HMCD, {"reward_credit": "shared"}, "reward_credit"),
        (SAL, {"actor_observation": "global"}, "actor_observation"),
        (MADDPG, {"exploration_std": -1.0}, "exploration_std"),
        (MADDPG, {"ent_coef": 0.1}, "ent_coef"),
    ],
)
def test_bad_arguments_raise_clear_errors(cls: type, kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        build(cls, **kwargs)


def test_policy_must_be_the_algorithms_own() -> None:
    with pytest.raises(ValueError, match="HMCDPolicy"):
        HMCD(MultiAgentPolicy, ToyUavEnv(n_uavs=3), **SMALL)
    assert type(MASAC(HMCDPolicy, ToyUavEnv(n_uavs=3), **SMALL).critic).__name__ == "AttentionCritic"


def test_missing_env_description_raises() -> None:
    with pytest.raises(ValueError, match="velocity_guidance"):
        build(HMCD, env=ToyUavEnv(n_uavs=2, expose_attributes=False))
    with pytest.raises(ValueError, match="observation_layout"):
        build(SAL, env=ToyUavEnv(n_uavs=2, expose_attributes=False))


@pytest.mark.parametrize(("cls", "match"), [(MADDPG, "non-finite actions"), (MASAC, "invalid values")])
def test_non_finite_actions_never_reach_the_buffer(cls: type, match: str) -> None:
    """Deterministic actors hit the rollout's check; Gaussian ones torch's distribution check first."""
    model = build(cls, learning_starts=0)
    last_layer = [module for module in model.actor.mu.modules() if isinstance(module, BatchedLinear)][-1]
    with th.no_grad():
        last_layer.bias.fill_(float("nan"))
    with pytest.raises(ValueError, match=match):
        model.learn(5)
    assert model.replay_buffer.pos == 0


def test_set_env_checks_the_agents() -> None:
    model = build(MASAC)
    model.set_env(ToyUavEnv(n_uavs=3))
    with pytest.raises(ValueError):
        model.set_env(ToyUavEnv(n_uavs=2))


def test_random_agent_is_uniform_and_drives_callbacks(tmp_path) -> None:
    model = build(RandomAgent)
    obs = np.zeros((4000, 13), np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (4000, 12) and np.abs(actions).max() <= 1.0
    assert abs(actions.mean()) < 0.02 and abs(actions.std() - 1 / np.sqrt(3)) < 0.02
    assert not np.array_equal(actions[0], actions[1])
    callback = EvalCallback(
        Monitor(ToyUavEnv(n_uavs=3)), eval_freq=20, n_eval_episodes=2, log_path=str(tmp_path), verbose=0
    )
    model.learn(60, callback=callback)
    assert model.num_timesteps == 60 and callback.n_calls == 60
    assert len(callback.evaluations_results) == 3


@pytest.mark.skipif(not th.cuda.is_available(), reason="needs CUDA")
@pytest.mark.parametrize("cls", LEARNERS)
def test_cuda(cls: type, tmp_path) -> None:
    model = build(cls, device="cuda")
    model.learn(40)
    assert next(model.policy.parameters()).is_cuda
    model.save(tmp_path / "model")
    loaded = cls.load(tmp_path / "model", device="cpu")
    obs = np.zeros((2, 13), np.float32)
    np.testing.assert_allclose(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0], atol=1e-5
    )
