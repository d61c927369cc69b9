"""rl_zoo3's ``record_video`` on a run trained by ``python -m sb3_hmcd.train`` (tiny scenario and budget)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sb3_hmcd import record_video, train

SMALL = ["--env-kwargs", "n_uavs:2", "ris_rows:2", "ris_cols:3", "horizon:10"]
FAST = ["-params", "learning_starts:20", "batch_size:16", "buffer_size:1000", "--verbose", "0", "--num-threads", "1"]


def test_prepare_argv_adds_the_defaults_and_takes_out_gym_packages() -> None:
    args, packages = record_video.prepare_argv(["--exp-id", "2", "--gym-packages", "my_pkg", "-n", "5"])
    assert args == ["--algo", "hmcd", "--env", "StarRisUvaa-v0", "-f", "logs", "--exp-id", "2", "-n", "5"]
    assert packages == ["star_ris_uvaa", "my_pkg"]


def test_record_video_of_a_trained_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import imageio_ffmpeg

    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.chdir(tmp_path)
    train.main(["-n", "30", "--seed", "0", "--eval-freq", "-1", *SMALL, *FAST])
    record_video.main(["--exp-id", "1", "-n", "12", "-o", "videos", "--deterministic"])
    (video,) = Path("videos").glob("*.mp4")
    assert video.name.startswith("final-model-hmcd-StarRisUvaa-v0")
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == 13  # VecVideoRecorder: the reset frame and one per step
