"""The paper as written, one flag: the env id, the zoo CLI, the sweep, the single trial and the main job."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import pytest
import torch as th
import yaml

import star_ris_uvaa
from experiments.commands import sweep as sweep_command
from experiments.commands import train as train_command
from experiments.commands import trial as trial_command
from experiments.presets import preset_hyperparams, preset_scenario
from experiments.sweep_specs import EXPERIMENTS
from sb3_hmcd import HMCD
from sb3_hmcd import train as zoo_train
from star_ris_uvaa.presets import PAPER_SCENARIO

#: The paper's learner values (Sec. VI-A, Algorithm 2 and eqs. 23-24, 29) that the defaults change.
PAPER_HMCD = {
    "train_freq": 1,
    "policy_kwargs": "dict(net_arch=[64, 64], n_critics=1)",
    "velocity_transition_fraction": 1.0,
    "clip_target_q": False,
}
TINY = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 10}


@pytest.fixture(autouse=True)
def _isolated(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)


def test_the_paper_env_id_is_the_env_with_eq_19_actions_and_eq_21_penalties() -> None:
    config = gym.make(star_ris_uvaa.PAPER_ENV_ID).unwrapped.config  # type: ignore[attr-defined]
    assert (config.horizontal_action, config.area_constraint, config.separation_constraint) == (
        "polar",
        "penalty",
        "penalty",
    )
    default = star_ris_uvaa.ScenarioConfig()
    others = {k: v for k, v in vars(config).items() if k not in PAPER_SCENARIO}
    assert others == {k: v for k, v in vars(default).items() if k not in PAPER_SCENARIO}
    overridden = gym.make(star_ris_uvaa.PAPER_ENV_ID, horizontal_action="cartesian").unwrapped
    assert overridden.config.horizontal_action == "cartesian"  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="unknown preset 'papers'; choose one of"):
        star_ris_uvaa.preset_scenario("papers")


def test_every_zoo_config_has_a_paper_section_that_changes_only_the_learners_text_values() -> None:
    for algo in ("hmcd", "masac", "maddpg", "sal", "random"):
        sections = yaml.safe_load((zoo_train.CONFIG_DIR / f"{algo}.yml").read_text())
        assert set(sections) == {star_ris_uvaa.ENV_ID, star_ris_uvaa.PAPER_ENV_ID}
    assert preset_hyperparams("paper", "hmcd") == PAPER_HMCD
    assert preset_hyperparams("paper", "masac") == {"train_freq": 1, "policy_kwargs": PAPER_HMCD["policy_kwargs"]}
    assert preset_hyperparams("paper", "sal") == {"policy_kwargs": PAPER_HMCD["policy_kwargs"]}  # every slot already
    assert preset_hyperparams("paper", "maddpg") == {}  # one deterministic critic per agent already
    assert preset_hyperparams("default", "hmcd") == preset_hyperparams("paper", "toward_ris") == {}
    with pytest.raises(ValueError, match="unknown preset"):
        preset_hyperparams("Paper", "hmcd")


def test_the_zoo_cli_runs_the_paper_from_its_env_id(tmp_path: Path) -> None:
    """``--env StarRisUvaaPaper-v0``: rl_zoo3 reads the id's section; HMCD trains one critic per agent
    with eq. 29 over the run and unclamped targets, on the polar / penalty env."""
    args = ["--algo", "hmcd", "--env", star_ris_uvaa.PAPER_ENV_ID, "-n", "60", "-f", str(tmp_path / "logs")]
    args += ["--env-kwargs", *(f"{k}:{v}" for k, v in TINY.items()), "-params", "learning_starts:20", "batch_size:8"]
    zoo_train.main(args)
    (run,) = (tmp_path / "logs" / "hmcd").glob(f"{star_ris_uvaa.PAPER_ENV_ID}_*")
    model = HMCD.load(run / f"{star_ris_uvaa.PAPER_ENV_ID}.zip", device="cpu")
    assert model.policy.critic.n_critics == 1
    assert model.velocity_transition_fraction == 1.0 and model.clip_target_q is False
    saved = (run / star_ris_uvaa.PAPER_ENV_ID / "args.yml").read_text()  # rl_zoo3's record of the command
    assert f"- - env\n    - {star_ris_uvaa.PAPER_ENV_ID}\n" in saved


def test_the_sweep_and_the_trial_take_the_preset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    specs = EXPERIMENTS["convergence_paper"].specs([0], 100, algos=["hmcd", "maddpg", "toward_ris"])
    by_algo = {spec.algo: spec for spec in specs}
    assert dict(by_algo["hmcd"].env_kwargs) == preset_scenario("paper")
    assert dict(by_algo["hmcd"].hyperparams) == PAPER_HMCD
    assert dict(by_algo["maddpg"].hyperparams) == {} and dict(by_algo["toward_ris"].env_kwargs) == preset_scenario(
        "paper"
    )
    # --env and --param win over the preset
    override = EXPERIMENTS["convergence_paper"].specs(
        [0], 100, algos=["hmcd"], env_kwargs={"horizontal_action": "cartesian"}, params={"clip_target_q": True}
    )[0]
    assert override.env_kwargs["horizontal_action"] == "cartesian" and override.hyperparams["clip_target_q"] is True
    with pytest.raises(SystemExit):
        sweep_command.build_parser().parse_args(["convergence", "--preset", "papers"])
    assert "argument --preset: invalid choice: 'papers'" in capsys.readouterr().err
    tiny = [f"{k}={v}" for k, v in TINY.items()]
    args = ["--algo", "toward_ris", "--preset", "paper", "--timesteps", "0", "--eval-episodes", "1", "--out", "t"]
    result = trial_command.main([*args, "--env", *tiny])
    recorded = json.loads((tmp_path / "t" / "result.json").read_text())
    assert recorded["scenario"]["area_constraint"] == "penalty" == result["scenario"]["separation_constraint"]


def test_the_main_job_trains_the_paper_preset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "job"
    overrides = [f"{k}={v}" for k, v in TINY.items()]
    train_command.main(
        ["--preset", "paper", "--timesteps", "40", "--eval-episodes", "1", "--out", str(out), *overrides]
    )
    printed = capsys.readouterr().out
    assert f"HMCD on {star_ris_uvaa.PAPER_ENV_ID} { ({**preset_scenario('paper'), **TINY}) }" in printed
    results = json.loads((out / "results.json").read_text())
    assert set(results["summary"]) == {"HMCD", "RandomAgent", "hover", "toward_ris", "best_scripted"}
