"""rl_zoo3 registration, Optuna samplers, configs and launcher arguments (no training runs here)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import optuna
import pytest
import rl_zoo3
import rl_zoo3.enjoy
import rl_zoo3.exp_manager
import rl_zoo3.hyperparams_opt
import rl_zoo3.train
import rl_zoo3.utils
import yaml

import sb3_hmcd
import star_ris_uvaa
from experiments.zoo_config import safe_value
from sb3_hmcd import enjoy, train, zoo
from sb3_hmcd.callbacks import DomainMetricsCallback, OptionalWandbCallback

CONFIGS = Path(__file__).resolve().parent.parent / "zoo_configs"
SMALL = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 10}
PAPER = {"learning_rate": 7e-4, "gamma": 0.90, "tau": 0.005, "batch_size": 256}


def test_register_patches_every_algos_reference() -> None:
    registered = zoo.register()
    assert registered == sb3_hmcd.ALGORITHMS == zoo.available_algorithms()  # the one registry
    assert {name: cls.__name__ for name, cls in sb3_hmcd.ALGORITHMS.items()} == zoo.ALGORITHM_NAMES
    assert registered["hmcd"] is sb3_hmcd.HMCD and registered["random"] is sb3_hmcd.RandomAgent
    for module in (rl_zoo3, rl_zoo3.utils, rl_zoo3.exp_manager, rl_zoo3.train, rl_zoo3.enjoy):
        for name, cls in registered.items():
            assert module.ALGOS[name] is cls
    for name in registered:
        assert rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[name] is zoo.SAMPLERS[name][0]
        assert rl_zoo3.hyperparams_opt.HYPERPARAMS_CONVERTER[name] is zoo.SAMPLERS[name][1]
    assert rl_zoo3.utils.ALGOS["sac"].__name__ == "SAC"  # rl_zoo3's own algorithms stay


def test_install_experiment_manager() -> None:
    zoo.install_experiment_manager()
    assert rl_zoo3.train.ExperimentManager is zoo.ExperimentManager
    assert issubclass(zoo.ExperimentManager, rl_zoo3.exp_manager.ExperimentManager)


@pytest.mark.parametrize("name", sorted(zoo.SAMPLERS))
def test_samplers_give_constructor_keywords(name: str) -> None:
    """Each sampler's output builds its algorithm, and the converter maps stored trial params alike."""
    env = gym.make(star_ris_uvaa.ENV_ID, **SMALL)
    sampler, converter = zoo.SAMPLERS[name]
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    trial = study.ask()
    n_actions = env.action_space.shape[0]
    hyperparams = sampler(trial, n_actions, 1, {})
    model = zoo.available_algorithms()[name]("MlpPolicy", env, **hyperparams)
    assert converter(trial.params) == hyperparams
    for key, value in hyperparams.items():
        if key == "train_freq":
            assert model.train_freq.frequency == value
        elif key != "policy_kwargs":
            assert getattr(model, key) == value
    if "policy_kwargs" in hyperparams:
        assert model.policy_kwargs["net_arch"] == hyperparams["policy_kwargs"]["net_arch"]


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yml")), ids=lambda p: p.name)
def test_configs_build_their_algorithm(path: Path) -> None:
    """Every config is keyed by the env ids (the defaults, and the paper as written) and its values construct
    the algorithm of its name; the paper's section differs only in the critics, HMCD's two deviations and HMCD's
    and MASAC's update rate (Algorithm 2's update after every slot where they ship one every second slot)."""
    config = yaml.safe_load(path.read_text())
    assert list(config) == [star_ris_uvaa.ENV_ID, star_ris_uvaa.PAPER_ENV_ID]
    paper = {
        key: value
        for key, value in config[star_ris_uvaa.PAPER_ENV_ID].items()
        if config[star_ris_uvaa.ENV_ID][key] != value
    }
    expected = (
        {"policy_kwargs": "dict(net_arch=[64, 64], n_critics=1)"} if path.stem in ("hmcd", "masac", "sal") else {}
    )
    if path.stem == "hmcd":
        expected |= {"velocity_transition_fraction": 1.0, "clip_target_q": False}
    if path.stem in ("hmcd", "masac"):
        assert config[star_ris_uvaa.ENV_ID]["train_freq"] == 2
        expected |= {"train_freq": 1}
    assert paper == expected
    hyperparams = dict(config[star_ris_uvaa.ENV_ID])
    callbacks = hyperparams.pop("callback")
    assert callbacks == ["sb3_hmcd.callbacks.DomainMetricsCallback", "sb3_hmcd.callbacks.OptionalWandbCallback"]
    assert isinstance(rl_zoo3.utils.get_callback_list({"callback": callbacks})[0], DomainMetricsCallback)
    n_timesteps = hyperparams.pop("n_timesteps")
    if "policy_kwargs" in hyperparams:  # a string, as rl_zoo3 reads it
        hyperparams["policy_kwargs"] = safe_value(hyperparams["policy_kwargs"], {}, "policy_kwargs")
        assert hyperparams["policy_kwargs"] == {"net_arch": [64, 64]}
    algorithm = zoo.available_algorithms()[path.stem]
    model = algorithm(env=gym.make(star_ris_uvaa.ENV_ID, **SMALL), **{**hyperparams, "buffer_size": 1})
    if path.stem == "random":
        return
    assert n_timesteps == 3000 * 100  # the paper's 3000 episodes of 100 slots
    for key, value in PAPER.items():
        assert getattr(model, key) == pytest.approx(value), key
    if path.stem == "maddpg":
        assert model.exploration_std == pytest.approx(0.01)
    else:
        assert float(model.ent_coef) == pytest.approx(0.01)


def test_every_config_value_has_a_source_comment() -> None:
    for path in CONFIGS.glob("*.yml"):
        for line in path.read_text().splitlines():
            if line.startswith("  ") and ":" in line and not line.strip().startswith("-"):
                key = line.split(":")[0].strip()
                if key != "callback":
                    assert "#" in line, f"{path.name}: {key} has no source comment"


def test_prepare_argv_defaults_and_user_flags_win() -> None:
    args = train.prepare_argv([])
    assert args[:4] == ["--algo", "hmcd", "--env", star_ris_uvaa.ENV_ID]
    assert Path(args[args.index("--conf-file") + 1]).resolve() == (CONFIGS / "hmcd.yml").resolve()
    assert args[-2:] == ["--gym-packages", "star_ris_uvaa"]

    args = train.prepare_argv(["--algo", "masac", "--gym-packages", "foo"])
    assert Path(args[args.index("--conf-file") + 1]).resolve() == (CONFIGS / "masac.yml").resolve()
    assert args[-3:] == ["--gym-packages", "star_ris_uvaa", "foo"]  # the last list wins in argparse

    args = train.prepare_argv(["--conf", "mine.yml", "--gym-packages", "star_ris_uvaa"])
    assert "--conf-file" not in args and args.count("--gym-packages") == 1

    args = enjoy.prepare_argv(["-f", "elsewhere"])
    assert "--no-render" in args and args[-2:] == ["--gym-packages", "star_ris_uvaa"]
    assert args.index("elsewhere") > args.index("logs")  # the user's folder comes last, so it wins


@pytest.mark.parametrize(
    ("environ", "offline"),
    [({}, True), ({"WANDB_MODE": "online"}, False), ({"WANDB_API_KEY": "x" * 40}, False)],
)
def test_wandb_offline_unless_configured(
    environ: dict[str, str], offline: bool, tmp_path: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("WANDB_CONFIG_DIR", str(tmp_path / "config"))
    monkeypatch.chdir(tmp_path)
    env = {**environ, "NETRC": str(tmp_path / "netrc")}
    assert train.wandb_offline_by_default(env) is offline
    assert (env.get("WANDB_MODE") == "offline") is offline


def test_wandb_login_keeps_online(tmp_path: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    netrc = tmp_path / "netrc"
    netrc.write_text("machine api.wandb.ai\n  login user\n  password " + "x" * 40 + "\n")
    netrc.chmod(0o600)
    monkeypatch.chdir(tmp_path)
    env = {"NETRC": str(netrc)}
    assert not train.wandb_offline_by_default(env) and "WANDB_MODE" not in env


def test_checkpoint_replay_buffer(tmp_path: Path) -> None:
    (tmp_path / "rl_model_20_steps.zip").touch()
    assert zoo.checkpoint_replay_buffer(str(tmp_path / "rl_model_20_steps.zip")) is None
    (tmp_path / "rl_model_replay_buffer_20_steps.pkl").touch()
    (tmp_path / "replay_buffer.pkl").touch()
    assert zoo.checkpoint_replay_buffer(str(tmp_path / "rl_model_20_steps.zip")) == str(
        tmp_path / "rl_model_replay_buffer_20_steps.pkl"
    )
    assert zoo.checkpoint_replay_buffer(str(tmp_path / "StarRisUvaa-v0.zip")) == str(tmp_path / "replay_buffer.pkl")


def test_optional_wandb_callback_wraps_wandb_callback_in_a_run(tmp_path: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    import wandb

    monkeypatch.setenv("WANDB_MODE", "disabled")
    with wandb.init(dir=str(tmp_path)):
        assert OptionalWandbCallback().active


def test_eval_env_is_seeded_separately(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The training env starts from ``seed``, the EvalCallback's env from ``seed + EVAL_SEED_OFFSET``."""
    monkeypatch.chdir(tmp_path)
    manager = zoo.ExperimentManager(
        argparse.Namespace(), "hmcd", star_ris_uvaa.ENV_ID, "logs", seed=3, env_kwargs=SMALL
    )
    for eval_env, seed in ((False, 3), (True, 3 + zoo.EVAL_SEED_OFFSET)):
        observation = manager.create_envs(1, eval_env=eval_env, no_log=True).reset()[0]
        expected, _ = gym.make(star_ris_uvaa.ENV_ID, **SMALL).reset(seed=seed)
        np.testing.assert_array_equal(observation, expected)
    assert manager.seed == 3
