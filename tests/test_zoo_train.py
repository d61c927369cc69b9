"""End to end through rl_zoo3: train with the repository's configs, record, resume, optimise, track, enjoy.

Every run uses the real ``zoo_configs/*.yml`` (the launcher's default ``--conf-file``) on a small
scenario with a tiny budget, in a temporary folder, with wandb offline.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import optuna
import pytest
import torch as th
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from sb3_hmcd import HMCD, enjoy, train

SMALL = ["--env-kwargs", "n_uavs:3", "ris_rows:2", "ris_cols:3", "horizon:10"]
FAST = ["-params", "learning_starts:20", "batch_size:16", "buffer_size:1000", "--verbose", "0", "--num-threads", "1"]
DOMAIN_TAGS = [
    "rollout/rate_mbps",
    "rollout/rate_k_mbps",
    "rollout/rate_j_mbps",
    "rollout/energy_kj",
    "rollout/qos_rate",
    "rollout/collisions",
    "rollout/out_of_bounds",
    "rollout/ris_objective",
    "rollout/attention_entropy",
]
RUN = Path("logs/hmcd/StarRisUvaa-v0_1")


@pytest.fixture(autouse=True)
def _offline(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """wandb offline, outputs in ``tmp_path``, and the torch thread count restored after ``--num-threads``."""
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.chdir(tmp_path)
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)


def _tags(folder: Path) -> set[str]:
    (event_file,) = folder.rglob("events.out.tfevents.*")
    accumulator = EventAccumulator(str(event_file))
    accumulator.Reload()
    return set(accumulator.Tags()["scalars"])


def _load(run: Path) -> HMCD:
    model = HMCD.load(run / "StarRisUvaa-v0.zip")
    if (run / "replay_buffer.pkl").exists():
        model.load_replay_buffer(run / "replay_buffer.pkl")
    return model


def test_train_records_checkpoints_and_resumes(tmp_path: Path) -> None:
    train.main(
        [
            "-n",
            "40",
            "--seed",
            "0",
            "--eval-freq",
            "20",
            "--eval-episodes",
            "1",
            "--save-freq",
            "20",
            "--save-replay-buffer",
            "-tb",
            "tb",
            *SMALL,
            *FAST,
        ]
    )
    for name in [
        "StarRisUvaa-v0.zip",
        "replay_buffer.pkl",
        "rl_model_20_steps.zip",
        "rl_model_replay_buffer_20_steps.pkl",
        "evaluations.npz",
        "episodes.csv",
        "progress.csv",
        "StarRisUvaa-v0/config.yml",
    ]:
        assert (RUN / name).is_file(), name
    tags = _tags(tmp_path / "tb")
    assert set(DOMAIN_TAGS) <= tags
    assert {"rollout/ep_rew_mean", "train/critic_loss", "train/actor_loss", "eval/mean_reward"} <= tags
    assert "rollout/rate_mbps" in (RUN / "progress.csv").read_text().splitlines()[0]
    evaluations = np.load(RUN / "evaluations.npz")
    assert list(evaluations["timesteps"]) == [20, 40]

    first = _load(RUN)
    assert first.num_timesteps == 40 and first.replay_buffer.size() == 40

    # -i from the final model: counters and buffer continue; -n counts the extra steps.
    train.main(
        [
            "-n",
            "30",
            "--seed",
            "1",
            "--eval-freq",
            "-1",
            "--save-replay-buffer",
            "-i",
            str(RUN / "StarRisUvaa-v0.zip"),
            *SMALL,
            *FAST,
        ]
    )
    resumed = _load(Path("logs/hmcd/StarRisUvaa-v0_2"))
    assert resumed.num_timesteps == 70
    assert resumed.replay_buffer.size() == 70
    assert resumed._episode_num == 7
    timesteps = [line.split(",")[0] for line in Path("logs/hmcd/StarRisUvaa-v0_2/episodes.csv").read_text().split()]
    assert [float(t) for t in timesteps[1:]] == [50.0, 60.0, 70.0]

    # -i from a checkpoint: its own replay buffer checkpoint is loaded. (SB3 saves a checkpoint before
    # storing the transition of that step, so the buffer holds one transition fewer than the counter.)
    checkpoint_buffer = HMCD.load(RUN / "rl_model_20_steps.zip")
    checkpoint_buffer.load_replay_buffer(RUN / "rl_model_replay_buffer_20_steps.pkl")
    assert checkpoint_buffer.num_timesteps == 20
    train.main(
        [
            "-n",
            "10",
            "--seed",
            "2",
            "--eval-freq",
            "-1",
            "--save-replay-buffer",
            "-i",
            str(RUN / "rl_model_20_steps.zip"),
            *SMALL,
            *FAST,
        ]
    )
    from_checkpoint = _load(Path("logs/hmcd/StarRisUvaa-v0_3"))
    assert from_checkpoint.num_timesteps == 30
    assert from_checkpoint.replay_buffer.size() == checkpoint_buffer.replay_buffer.size() + 10


def test_enjoy_loads_a_trained_agent(capsys: pytest.CaptureFixture[str]) -> None:
    train.main(["-n", "30", "--seed", "0", "--eval-freq", "-1", *SMALL, *FAST])
    capsys.readouterr()
    enjoy.main(["--exp-id", "1", "-n", "25"])
    out = capsys.readouterr().out
    assert f"Loading {RUN / 'StarRisUvaa-v0.zip'}" in out
    assert out.count("Episode Reward:") == 2  # two full 10-slot episodes in 25 steps
    assert isinstance(HMCD.load(RUN / "StarRisUvaa-v0.zip"), HMCD)


def test_enjoy_records_viewer_episodes_on_request(capsys: pytest.CaptureFixture[str]) -> None:
    """``--env-kwargs record_episodes:'FOLDER'`` reaches the env (not ScenarioConfig), which saves every episode."""
    from star_ris_uvaa.episode import Episode

    train.main(["-n", "40", "--seed", "0", "--eval-freq", "-1", *SMALL, *FAST])
    enjoy.main(["--exp-id", "1", "-n", "25", "--env-kwargs", "record_episodes:'episodes'"])
    assert capsys.readouterr().out.count("Episode Reward:") == 2
    files = sorted(Path("episodes").glob("episode_*.npz"))
    assert [p.name for p in files] == ["episode_0000.npz", "episode_0001.npz"]
    assert Episode.load(files[0]).n_slots == 10 and Episode.load(files[0]).n_uavs == 3


def test_optimize_shares_a_journal_study(tmp_path: Path) -> None:
    storage = tmp_path / "optuna" / "study.log"
    args = [
        "-optimize",
        "--storage",
        str(storage),
        "--study-name",
        "hmcd-small",
        "-n",
        "30",
        "--n-evaluations",
        "1",
        "--eval-episodes",
        "1",
        "--sampler",
        "random",
        "--pruner",
        "none",
        "--no-optim-plots",
        "--num-threads",
        "1",
        *SMALL,
        "-params",
        "learning_starts:20",
        "buffer_size:1000",
        "--verbose",
        "0",
    ]
    train.main([*args, "--n-trials", "1", "--seed", "0"])
    train.main([*args, "--n-trials", "1", "--seed", "1"])  # a second worker joins the same study
    backend = optuna.storages.journal.JournalFileBackend(str(storage))
    study = optuna.load_study(study_name="hmcd-small", storage=optuna.storages.JournalStorage(backend))
    trials = study.get_trials(states=[optuna.trial.TrialState.COMPLETE])
    assert len(trials) == 2
    assert {"learning_rate", "gamma", "batch_size", "ent_coef", "attention_dim"} <= set(trials[0].params)
    assert list(Path("logs/hmcd").glob("report_*.csv"))


def test_track_writes_offline_wandb_run(tmp_path: Path) -> None:
    """``--track`` with no account and no network: an offline run whose log holds the domain metrics."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("WANDB_")}
    env.update(HOME=str(tmp_path), WANDB_CONFIG_DIR=str(tmp_path / ".config"), WANDB_SILENT="true")
    command = [
        sys.executable,
        "-m",
        "sb3_hmcd.train",
        "--track",
        "--wandb-project-name",
        "hmcd-test",
        "-n",
        "40",
        "--seed",
        "0",
        "--eval-freq",
        "-1",
        *SMALL,
        *FAST,
    ]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=240, check=False)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    (log,) = tmp_path.glob("wandb/offline-run-*/run-*.wandb")
    content = log.read_bytes()
    for tag in [*DOMAIN_TAGS, "rollout/ep_rew_mean", "train/critic_loss"]:
        assert tag.encode() in content, tag
    assert _tags(tmp_path / "runs") >= set(DOMAIN_TAGS)
    dry_run = subprocess.run(
        [sys.executable, "-m", "wandb", "sync", "--dry-run", str(log.parent)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert dry_run.returncode == 0 and "Would sync 1 run" in dry_run.stdout + dry_run.stderr


def test_every_config_trains() -> None:
    """Each algorithm's config runs a few updates through the launcher (the configs cannot rot)."""
    for algo in ["hmcd", "masac", "maddpg", "sal", "random"]:
        fast = ["--verbose", "0", "--num-threads", "1"] if algo == "random" else FAST
        train.main(
            ["--algo", algo, "-n", "30", "--seed", "0", "--eval-freq", "-1", "--log-interval", "1", *SMALL, *fast]
        )
        run = Path("logs") / algo / "StarRisUvaa-v0_1"
        assert (run / "StarRisUvaa-v0.zip").is_file()
        assert "rollout/rate_mbps" in (run / "progress.csv").read_text()
