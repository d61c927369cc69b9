"""The faster update paths train bit for bit like the plain ones they replace."""

from __future__ import annotations

import pytest
import torch as th
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.sac.policies import SACPolicy
from toy_env import SMALL, ToyUavEnv, single_thread

from sb3_hmcd import HMCD, MADDPG, MASAC, SAL
from sb3_hmcd.common import multi_agent_sac
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC, soft_update
from sb3_hmcd.common.policies import MultiAgentPolicy

_single_thread = pytest.fixture(autouse=True)(single_thread)


def trained(cls: type[MultiAgentSAC]) -> list[th.Tensor]:
    """Every parameter (actors, critics and their targets) after 300 slots on the toy env, 236 of them learning."""
    model = cls("MlpPolicy", ToyUavEnv(n_uavs=3), **{**SMALL, "batch_size": 32, "learning_starts": 64, "seed": 4})
    model.learn(300)
    return [p.detach().clone() for p in model.policy.state_dict().values()]


@pytest.mark.parametrize("cls", [HMCD, MASAC, MADDPG, SAL])
def test_training_is_bit_identical_to_sb3s_soft_update_and_training_mode(cls, monkeypatch) -> None:
    new = trained(cls)
    monkeypatch.setattr(multi_agent_sac, "soft_update", polyak_update)
    monkeypatch.setattr(MultiAgentPolicy, "set_training_mode", SACPolicy.set_training_mode)
    old = trained(cls)
    assert len(new) == len(old)
    assert all(th.equal(a, b) for a, b in zip(new, old))
    start = cls("MlpPolicy", ToyUavEnv(n_uavs=3), **{**SMALL, "batch_size": 32, "seed": 4})
    assert not all(th.equal(a, b) for a, b in zip(new, start.policy.state_dict().values()))  # it did learn


def test_soft_update_is_polyak_averaging_and_checks_the_lengths() -> None:
    online, target = [th.full((3, 2), 2.0), th.ones(4)], [th.zeros(3, 2), th.full((4,), 3.0)]
    soft_update(online, target, 0.25)
    assert th.equal(target[0], th.full((3, 2), 0.5)) and th.equal(target[1], th.full((4,), 2.5))
    with pytest.raises(ValueError, match="2 target tensors from 1 online"):
        soft_update(online[:1], target, 0.25)


def test_training_mode_is_still_switched() -> None:
    model = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **SMALL)
    model.policy.set_training_mode(False)
    assert not model.actor.training and not model.critic.training
    model.policy.set_training_mode(True)
    assert model.actor.training and model.critic.training and model.policy.training
