"""Checkpointed trials (experiments.trial_state, run_trial's checkpoint_every) resume bit-identically, no Ray.

A trial interrupted right after a checkpoint and started again on that checkpoint folder (a fresh model,
env and buffer, rebuilt from the files) must give exactly the numbers of one uninterrupted ``learn``:
the same training episodes, learning-curve points and final evaluation, float for float.
"""

from __future__ import annotations

import json
import pickle
import random
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th

from experiments.trial import TrialSpec, run_trial
from experiments.trial_state import load_checkpoint, rng_state, save_checkpoint
from experiments.zoo_config import make_env
from sb3_hmcd import HMCD

TINY = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
PARAMS = {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000}
#: Result keys that differ between runs by nature (wall times) or by design (how the run was cut).
UNSTABLE = ("train_seconds", "total_seconds", "checkpoint_every", "resumed_at")


class Interrupted(Exception):
    """Raised by the test's report callable to stop a trial right after a checkpoint."""


def stable(result: dict[str, Any]) -> str:
    return json.dumps({k: v for k, v in result.items() if k not in UNSTABLE}, sort_keys=True)


@pytest.fixture(autouse=True)
def _threads() -> Any:
    threads = th.get_num_threads()
    yield
    th.set_num_threads(threads)


@pytest.mark.parametrize("algo", ["hmcd", "maddpg", "sal"])
def test_a_resumed_trial_is_bit_identical_to_an_uninterrupted_one(algo: str, tmp_path: Path) -> None:
    spec = TrialSpec(algo, 3, 200, TINY, PARAMS, eval_episodes=2, eval_every=60)
    reference = run_trial(spec)  # one learn(200) call, no checkpoint
    assert reference["resumed_at"] == [] and len(reference["history"]) == 10 and len(reference["curve"]) == 3

    folder = tmp_path / "checkpoint"
    # cut once in the random warm-up (learning starts after 50 slots) and once while learning
    for stop in (40, 120):

        def interrupt(metrics: dict[str, Any], checkpoint: Path | None, stop: int = stop) -> None:
            if checkpoint is not None and metrics["timesteps"] >= stop:
                raise Interrupted

        with pytest.raises(Interrupted):
            run_trial(spec, checkpoint_every=40, checkpoint_dir=folder, report=interrupt)
        # put every generator elsewhere: the resumed run must take them from the checkpoint
        random.seed(stop)
        np.random.seed(stop)  # noqa: NPY002
        th.manual_seed(stop)
    resumed = run_trial(spec, checkpoint_every=40, checkpoint_dir=folder)
    assert resumed["resumed_at"] == [40, 120]
    assert stable(resumed) == stable(reference)


def test_checkpoint_round_trip_restores_counters_generators_env_and_buffer(tmp_path: Path) -> None:
    model = HMCD("MlpPolicy", make_env(TINY), seed=5, learning_starts=30, batch_size=16, buffer_size=500, device="cpu")
    model.learn(60)
    before = rng_state(model)
    env_before = model.get_env().envs[0].unwrapped._simulator.rng.bit_generator.state
    save_checkpoint(tmp_path / "c", model, {"note": 1})
    np.random.seed(0)  # noqa: NPY002
    restored, extra = load_checkpoint(tmp_path / "c", HMCD)
    assert extra == {"note": 1}
    assert restored.num_timesteps == 60 and restored._episode_num == model._episode_num == 3
    assert restored._n_updates == model._n_updates > 0
    np.testing.assert_array_equal(restored._last_obs, model._last_obs)
    after = rng_state(restored)
    assert pickle.dumps(after["numpy"]) == pickle.dumps(before["numpy"]) and after["python"] == before["python"]
    assert th.equal(after["torch"], before["torch"]) and after["action_space"] == before["action_space"]
    assert restored.get_env().envs[0].unwrapped._simulator.rng.bit_generator.state == env_before
    for name in ("observations", "actions", "rewards", "agent_rewards", "dones"):
        np.testing.assert_array_equal(getattr(restored.replay_buffer, name), getattr(model.replay_buffer, name))
    assert restored.replay_buffer.pos == 60 and restored.replay_buffer.buffer_size == 500
    for ours, theirs in zip(restored.policy.state_dict().values(), model.policy.state_dict().values()):
        assert th.equal(ours, theirs)


def test_checkpoints_must_fall_on_episode_boundaries() -> None:
    spec = TrialSpec("hmcd", 0, 100, TINY, PARAMS, eval_episodes=1)
    with pytest.raises(ValueError, match="multiple of the episode length 20"):
        run_trial(spec, checkpoint_every=30)


def test_a_checkpoint_survives_a_kill_between_the_renames(tmp_path: Path) -> None:
    """save_checkpoint swaps folders by renames: after any of its steps a complete checkpoint is found."""
    from experiments.trial_state import checkpoint_folder

    model = HMCD("MlpPolicy", make_env(TINY), seed=0, learning_starts=100, device="cpu")
    model.learn(40)
    folder = tmp_path / "checkpoint"
    save_checkpoint(folder, model, {"round": 1})
    assert checkpoint_folder(folder) == folder and not list(tmp_path.glob("checkpoint.*"))
    folder.rename(tmp_path / "checkpoint.old")  # killed after moving the old one away, before the new one
    assert checkpoint_folder(folder) == tmp_path / "checkpoint.old"
    _, extra = load_checkpoint(tmp_path / "checkpoint.old", HMCD)
    assert extra == {"round": 1}
    assert checkpoint_folder(tmp_path / "elsewhere") is None


def test_a_damaged_or_unlisted_checkpoint_falls_back_to_the_previous_complete_one(tmp_path: Path) -> None:
    """The trial checkpoint is the zoo CLI's format: a manifest (SHA-256) written last, checked on every scan."""
    import shutil

    from experiments.trial_state import checkpoint_folder, is_checkpoint

    model = HMCD("MlpPolicy", make_env(TINY), seed=0, learning_starts=100, device="cpu")
    model.learn(40)
    folder = tmp_path / "checkpoint"
    save_checkpoint(folder, model, {"round": 1})
    assert {path.name for path in folder.iterdir()} == {
        "model.zip",
        "replay_buffer.pkl",
        "state.pkl",
        "model.manifest.json",
    }
    shutil.copytree(folder, tmp_path / "checkpoint.old")
    buffer = folder / "replay_buffer.pkl"
    data = bytearray(buffer.read_bytes())
    data[len(data) // 2] ^= 0xFF  # same size, other content
    buffer.write_bytes(bytes(data))
    assert not is_checkpoint(folder) and checkpoint_folder(folder) == tmp_path / "checkpoint.old"
    (tmp_path / "checkpoint.old" / "model.manifest.json").unlink()  # never committed: never used
    assert checkpoint_folder(folder) is None
