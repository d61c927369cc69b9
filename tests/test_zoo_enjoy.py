"""``python -m sb3_hmcd.enjoy`` on a model that does not fit the env: an error naming the file, the sizes and
the agent counts before SB3 fails; rl_zoo3's module is left as it was."""

from __future__ import annotations

import types
from collections.abc import Iterator
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import rl_zoo3.enjoy
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_hmcd import enjoy, train

SMALL = ["n_uavs:3", "ris_rows:2", "ris_cols:3", "horizon:10"]
FAST = ["-params", "learning_starts:20", "batch_size:16", "buffer_size:1000", "--verbose", "0", "--num-threads", "1"]
MODEL = Path("logs/hmcd/StarRisUvaa-v0_1/StarRisUvaa-v0.zip")


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with an HMCD run of 3 UAVs, 30 slots (``logs/hmcd/StarRisUvaa-v0_1``)."""
    folder = tmp_path_factory.mktemp("enjoy")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)
        patch.setenv("WANDB_MODE", "offline")
        threads = th.get_num_threads()
        try:
            train.main(["-n", "30", "--seed", "0", "--eval-freq", "-1", "--env-kwargs", *SMALL, *FAST])
        finally:
            th.set_num_threads(threads)
    assert (folder / MODEL).is_file()
    return folder


@pytest.fixture
def in_run_folder(trained: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.chdir(trained)
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)


@pytest.mark.usefixtures("in_run_folder")
def test_enjoy_with_another_n_uavs_names_the_model_the_sizes_and_n_uavs() -> None:
    algorithms, create = rl_zoo3.enjoy.ALGOS, rl_zoo3.enjoy.create_test_env
    with pytest.raises(ValueError) as error:
        enjoy.main(["--exp-id", "1", "-n", "5", "--env-kwargs", "n_uavs:2"])
    message = str(error.value)
    assert message.startswith(f"{MODEL}: the model does not fit the env")
    assert "observations of shape (13,) and gives actions of shape (12,)" in message
    assert "the env gives observations of shape (10,) and takes actions of shape (8,)" in message
    assert "the model has 3 agents and the env 2" in message and "--env-kwargs n_uavs:3" in message
    assert rl_zoo3.enjoy.ALGOS is algorithms and rl_zoo3.enjoy.create_test_env is create


@pytest.mark.usefixtures("in_run_folder")
def test_enjoy_runs_a_model_that_fits(capsys: pytest.CaptureFixture[str]) -> None:
    enjoy.main(["--exp-id", "1", "-n", "12", "--env-kwargs", "ris_rows:3"])  # the STAR-RIS size is not in a space
    assert capsys.readouterr().out.count("Episode Reward:") == 1


def _vec(observations: int, actions: int) -> DummyVecEnv:
    spaces = (gymnasium.spaces.Box(-1, 1, (observations,), np.float32), gymnasium.spaces.Box(-1, 1, (actions,)))

    class Env(gymnasium.Env):
        observation_space, action_space = spaces

    return DummyVecEnv([Env])


def test_check_model_fits_env_compares_both_spaces() -> None:
    env = _vec(13, 12)
    model = types.SimpleNamespace(observation_space=env.observation_space, action_space=env.action_space)
    enjoy.check_model_fits_env("model.zip", model, env)  # fits: no error
    with pytest.raises(
        ValueError, match=r"model\.zip: .*gives actions of shape \(6,\).*takes actions of shape \(12,\)"
    ):
        enjoy.check_model_fits_env(
            "model.zip", types.SimpleNamespace(**{**vars(model), "action_space": _vec(13, 6).action_space}), env
        )
    with pytest.raises(ValueError) as error:
        enjoy.check_model_fits_env("m.zip", types.SimpleNamespace(**vars(_vec(10, 8))), env)
    assert "observations of shape (10,)" in str(error.value) and "agents" not in str(error.value)  # no n_agents
