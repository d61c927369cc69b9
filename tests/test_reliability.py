"""Training runs that survive faults: run folders, killed checkpoints, resumes, damaged files, unsafe input.

Real launcher processes are started (and SIGKILLed) where the fault is a process's: two trainings
started together, a kill while a checkpoint's replay buffer is being written (the launcher run by
``tests/kill_while_writing.py``, which monkeypatches :func:`sb3_hmcd.common.model_files.atomic_file`). Every damaged
or mismatched file must give an error that names the file and what is wrong, and leave no run folder.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rl_zoo3.exp_manager
import torch as th
import yaml
from toy_env import ToyUavEnv

from sb3_hmcd import HMCD, RandomAgent, train
from sb3_hmcd.checkpoints import CheckpointError, newest_complete_pair, read_pair
from sb3_hmcd.common.model_files import ModelFileError, ReplayBufferFileError
from sb3_hmcd.run_folders import load_args_yaml, reserve_run_folder

SMALL = ["--env-kwargs", "n_uavs:2", "ris_rows:2", "ris_cols:3", "horizon:10"]
FAST = [
    "-params",
    "learning_starts:20",
    "batch_size:16",
    "buffer_size:1000000",
    "--verbose",
    "0",
    "--num-threads",
    "1",
    "--eval-freq",
    "-1",
]
CHECKPOINTED = ["--save-freq", "20", "--save-replay-buffer"]
RUNS = Path("logs/hmcd")
TOY = {"learning_starts": 10, "batch_size": 8, "buffer_size": 200, "seed": 0}


def _env() -> dict[str, str]:
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, WANDB_MODE="offline", WANDB_SILENT="true", OMP_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join([str(root), str(root / "envs"), env.get("PYTHONPATH", "")])
    return env


def _launch(cwd: Path, *args: str, kill_while_writing: str | None = None) -> subprocess.Popen[str]:
    """``python -m sb3_hmcd.train args``; with ``kill_while_writing`` (a glob) killed while writing such a file."""
    launcher = ["-m", "sb3_hmcd.train"]
    if kill_while_writing is not None:
        launcher = [str(Path(__file__).with_name("kill_while_writing.py")), kill_while_writing]
    command = [sys.executable, *launcher, *args, *SMALL, *FAST]
    return subprocess.Popen(command, cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _finish(process: subprocess.Popen[str], timeout: float = 300) -> tuple[int, str]:
    output, _ = process.communicate(timeout=timeout)
    return process.returncode, output


def _runs(cwd: Path) -> list[str]:
    return sorted(path.name for path in (cwd / RUNS).iterdir() if path.is_dir())


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 50-step run with checkpoints (and buffers) at 20 and 40 and a final model with its buffer."""
    cwd = tmp_path_factory.mktemp("finished")
    code, output = _finish(_launch(cwd, "-n", "50", "--seed", "0", *CHECKPOINTED))
    assert code == 0, output[-3000:]
    return cwd / RUNS / "StarRisUvaa-v0_1"


@pytest.fixture
def run_copy(finished_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A private copy of :func:`finished_run` in ``tmp_path/logs/hmcd`` (the cwd), torch threads restored."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("WANDB_MODE", "offline")
    shutil.copytree(finished_run, tmp_path / RUNS / finished_run.name)
    threads = th.get_num_threads()
    yield tmp_path / RUNS / finished_run.name
    th.set_num_threads(threads)


def _resume(*args: str) -> None:
    train.main(["-n", "10", "--seed", "1", *args, *SMALL, *FAST])


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


# --------------------------------------------------------------------------- run folders
def test_two_runs_started_together_get_folders_of_their_own(tmp_path: Path) -> None:
    first, second = (_launch(tmp_path, "-n", "40", "--seed", str(seed)) for seed in (0, 1))
    for process in (first, second):
        code, output = _finish(process)
        assert code == 0, output[-3000:]
    assert _runs(tmp_path) == ["StarRisUvaa-v0_1", "StarRisUvaa-v0_2"]
    seeds = set()
    for run in (tmp_path / RUNS).iterdir():
        seeds.add(load_args_yaml(run / "StarRisUvaa-v0" / "args.yml")["seed"])
        rows = (run / "episodes.csv").read_text().split()[1:]
        assert [float(row.split(",")[0]) for row in rows] == [10.0, 20.0, 30.0, 40.0]  # one run's episodes only
        assert HMCD.load(run / "StarRisUvaa-v0.zip").num_timesteps == 40
    assert seeds == {0, 1}


def _reserve_at(start: float, log_path: str) -> str:
    time.sleep(max(0.0, start - time.time()))
    return reserve_run_folder(log_path, "StarRisUvaa-v0")


def test_reserve_run_folder_under_a_race(tmp_path: Path) -> None:
    (tmp_path / "StarRisUvaa-v0_3").mkdir()  # rl_zoo3 starts above the highest existing number
    start = time.time() + 1.0
    with ProcessPoolExecutor(8) as pool:
        folders = list(pool.map(_reserve_at, [start] * 8, [str(tmp_path)] * 8))
    assert sorted(int(Path(f).name.rsplit("_", 1)[1]) for f in folders) == list(range(4, 12))
    assert reserve_run_folder(str(tmp_path), "StarRisUvaa-v0", "_abc").endswith("StarRisUvaa-v0_12_abc")


# --------------------------------------------------------------------------- killed checkpoints
def test_sigkill_while_a_checkpoint_buffer_is_written_then_resume_from_the_folder(tmp_path: Path) -> None:
    process = _launch(
        tmp_path,
        "-n",
        "60",
        "--seed",
        "0",
        *CHECKPOINTED,
        kill_while_writing="rl_model_replay_buffer_40_steps.pkl",
    )
    code, output = _finish(process)
    assert code == -signal.SIGKILL, output[-3000:]
    run = tmp_path / RUNS / "StarRisUvaa-v0_1"
    names = {path.name for path in run.iterdir()}
    for steps, kept in ((20, True), (40, False)):
        pair = {
            f"rl_model_{steps}_steps.zip",
            f"rl_model_replay_buffer_{steps}_steps.pkl",
            f"rl_model_{steps}_steps.manifest.json",
        }
        assert (pair <= names) if kept else not (pair & names), names
    assert any(name.endswith(".tmp") for name in names)  # the half-written buffer never took the real name

    code, output = _finish(_launch(tmp_path, "-n", "20", "--seed", "1", "--save-replay-buffer", "-i", str(run)))
    assert code == 0, output[-3000:]
    assert f"newest complete checkpoint of {run}: {run / 'rl_model_20_steps.zip'}" in output
    resumed = HMCD.load(tmp_path / RUNS / "StarRisUvaa-v0_2" / "StarRisUvaa-v0.zip")
    assert resumed.num_timesteps == 40
    resumed.load_replay_buffer(tmp_path / RUNS / "StarRisUvaa-v0_2" / "replay_buffer.pkl")
    # the step-20 checkpoint holds its 20 transitions, the resumed run added 20
    assert resumed.replay_buffer.size() == 20 + 20 and resumed.replay_buffer.buffer_size == 1_000_000


def test_truncated_buffers_are_named_and_the_folder_resumes_from_the_newest_complete_pair(run_copy: Path) -> None:
    _truncate(run_copy / "replay_buffer.pkl")
    _truncate(run_copy / "rl_model_replay_buffer_40_steps.pkl")
    with pytest.raises(CheckpointError, match=r"rl_model_replay_buffer_40_steps\.pkl: \d+ bytes, but .*truncated"):
        _resume("-i", str(run_copy / "rl_model_40_steps.zip"))
    assert _runs(Path.cwd()) == [run_copy.name]  # the failed resume left no run folder behind
    pair, skipped = newest_complete_pair(run_copy)
    assert pair.model.name == "rl_model_20_steps.zip" and len(skipped) == 2
    _resume("-i", str(run_copy))
    assert HMCD.load(RUNS / "StarRisUvaa-v0_2" / "StarRisUvaa-v0.zip").num_timesteps == 30


def test_an_older_versions_truncated_buffer_is_named(run_copy: Path) -> None:
    """Without manifests (checkpoints of the previous version) a truncated pickle is still named."""
    for manifest in run_copy.glob("*.manifest.json"):
        manifest.unlink()
    _truncate(run_copy / "rl_model_replay_buffer_40_steps.pkl")
    with pytest.raises(CheckpointError, match=r"rl_model_replay_buffer_40_steps\.pkl: damaged .*pickle data was"):
        _resume("-i", str(run_copy / "rl_model_40_steps.zip"))
    assert _runs(Path.cwd()) == [run_copy.name]
    _truncate(run_copy / "replay_buffer.pkl")
    pair, skipped = newest_complete_pair(run_copy)
    assert pair.model.name == "rl_model_20_steps.zip" and any("no pickle STOP" in reason for reason in skipped)


# --------------------------------------------------------------------------- resume pairing
def test_resume_without_a_buffer_is_an_error_unless_asked_for(run_copy: Path, capsys: Any) -> None:
    (run_copy / "rl_model_replay_buffer_20_steps.pkl").unlink()
    with pytest.raises(CheckpointError, match=r"rl_model_replay_buffer_20_steps\.pkl: missing, but .*manifest"):
        _resume("-i", str(run_copy / "rl_model_20_steps.zip"))
    for manifest in run_copy.glob("*.manifest.json"):
        manifest.unlink()  # an older version's checkpoint without a buffer
    with pytest.raises(CheckpointError, match=r"no replay buffer was saved with this model.*--resume-without-buffer"):
        _resume("-i", str(run_copy / "rl_model_20_steps.zip"))
    assert _runs(Path.cwd()) == [run_copy.name]
    _resume("-i", str(run_copy / "rl_model_20_steps.zip"), train.RESUME_WITHOUT_BUFFER, "--save-replay-buffer")
    assert "Continuing with an empty replay buffer" in capsys.readouterr().out
    resumed = HMCD.load(RUNS / "StarRisUvaa-v0_2" / "StarRisUvaa-v0.zip")
    resumed.load_replay_buffer(RUNS / "StarRisUvaa-v0_2" / "replay_buffer.pkl")
    assert resumed.num_timesteps == 30 and resumed.replay_buffer.size() == 10


def test_a_checkpoint_never_takes_a_later_replay_buffer(run_copy: Path) -> None:
    for manifest in run_copy.glob("*.manifest.json"):
        manifest.unlink()
    (run_copy / "rl_model_replay_buffer_20_steps.pkl").unlink()
    with pytest.raises(CheckpointError, match="no replay buffer was saved with this model"):
        _resume("-i", str(run_copy / "rl_model_20_steps.zip"))  # replay_buffer.pkl (step 50) is not its buffer
    shutil.copy(run_copy / "rl_model_40_steps.zip", run_copy / "best_model.zip")
    mismatch = r"replay_buffer\.pkl: not the replay buffer of .*best_model\.zip: it was saved at step 50"
    with pytest.raises(CheckpointError, match=mismatch):
        _resume("-i", str(run_copy / "best_model.zip"))
    assert _runs(Path.cwd()) == [run_copy.name]


def test_a_buffer_of_another_swarm_is_refused_before_training(tmp_path: Path) -> None:
    eight = HMCD("MlpPolicy", ToyUavEnv(n_uavs=8), **TOY)
    eight.learn(20)
    eight.save_replay_buffer(tmp_path / "eight.pkl")
    four = HMCD("MlpPolicy", ToyUavEnv(n_uavs=4), **TOY)
    own = four.replay_buffer
    with pytest.raises(ReplayBufferFileError) as error:
        four.load_replay_buffer(tmp_path / "eight.pkl")
    message = str(error.value)
    assert "eight.pkl" in message and "8 agents' rewards, the model has 4 agents" in message
    assert "observation_space is Box(28,), the model's Box(16,)" in message
    assert four.replay_buffer is own  # the model keeps its own buffer
    with pytest.raises(ReplayBufferFileError, match="no such replay buffer file"):
        four.load_replay_buffer(tmp_path / "missing.pkl")


# --------------------------------------------------------------------------- damaged model files
def _rezip(source: Path, target: Path, drop: str = "", replace: dict[str, bytes] | None = None) -> None:
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for name in old.namelist():
            if name != drop:
                new.writestr(name, (replace or {}).get(name, old.read(name)))


def _legacy_data(source: Path) -> bytes:
    with zipfile.ZipFile(source) as archive:
        data = json.loads(archive.read("data"))
    data.pop("saved_by_algorithm")
    return json.dumps(data).encode()


def _damage(case: str, model: Path, target: Path) -> None:
    raw = model.read_bytes()
    if case == "empty":
        target.write_bytes(b"")
    elif case == "truncated":
        target.write_bytes(raw[: len(raw) // 2])
    elif case == "not a zip":
        target.write_bytes(os.urandom(4096))
    elif case == "bit flip":  # inside the compressed policy weights: CRC or inflate error
        with zipfile.ZipFile(model) as archive:
            info = archive.getinfo("policy.pth")
        offset = info.header_offset + 30 + len(info.filename) + len(info.extra) + info.compress_size // 2
        target.write_bytes(raw[:offset] + bytes([raw[offset] ^ 0xFF]) + raw[offset + 1 :])
    elif case == "no data":
        _rezip(model, target, drop="data")
    elif case == "no policy.pth":
        _rezip(model, target, drop="policy.pth")
    elif case == "data not JSON":
        _rezip(model, target, replace={"data": b"{not json"})
    elif case == "no optimizer state":
        _rezip(model, target, drop="actor.optimizer.pth")
    elif case == "older file of another algorithm":
        _rezip(model, target, replace={"data": _legacy_data(model)})


DAMAGED = {
    "missing": "no such model file",
    "empty": "empty",
    "truncated": "not a zip archive",
    "not a zip": "not a zip archive",
    "bit flip": "damaged",
    "no data": "no 'data' entry",
    "no policy.pth": "no 'policy.pth'",
    "data not JSON": "not valid JSON",
    "no optimizer state": "cannot be loaded as HMCD: the file has no 'policy.optimizer' state",
}


@pytest.fixture(scope="module")
def saved_models(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("models")
    HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **TOY).save(folder / "hmcd.zip")
    RandomAgent("MlpPolicy", ToyUavEnv(n_uavs=2)).save(folder / "random.zip")
    return {"hmcd": folder / "hmcd.zip", "random": folder / "random.zip"}


@pytest.mark.parametrize("case", list(DAMAGED))
def test_damaged_model_files_name_the_file_and_the_damage(case: str, saved_models: dict[str, Path], tmp_path: Path):
    target = tmp_path / "damaged.zip"
    _damage(case, saved_models["hmcd"], target)
    with pytest.raises(ModelFileError) as error:
        HMCD.load(target)
    assert str(error.value).startswith(str(target)) and DAMAGED[case] in str(error.value), str(error.value)


def test_a_file_of_another_algorithm_is_named(saved_models: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(ModelFileError, match=r"random\.zip: saved by RandomAgent, not HMCD; load it with RandomAgent"):
        HMCD.load(saved_models["random"])
    with pytest.raises(ModelFileError, match=r"hmcd\.zip: saved by HMCD, not RandomAgent"):
        RandomAgent.load(saved_models["hmcd"])
    _damage("older file of another algorithm", saved_models["hmcd"], tmp_path / "old.zip")
    with pytest.raises(ModelFileError, match=r"old\.zip: cannot be loaded as RandomAgent: .*'policy.optimizer'"):
        RandomAgent.load(tmp_path / "old.zip")


def test_resuming_from_a_damaged_model_leaves_no_run_folder(run_copy: Path) -> None:
    _truncate(run_copy / "rl_model_40_steps.zip")
    with pytest.raises(CheckpointError, match=r"rl_model_40_steps\.zip: \d+ bytes, but"):
        _resume("-i", str(run_copy / "rl_model_40_steps.zip"))
    for manifest in run_copy.glob("*.manifest.json"):
        manifest.unlink()  # an older version's folder: the model itself is checked
    with pytest.raises(ModelFileError, match=r"rl_model_40_steps\.zip: not a zip archive"):
        _resume("-i", str(run_copy / "rl_model_40_steps.zip"))
    assert _runs(Path.cwd()) == [run_copy.name]


# --------------------------------------------------------------------------- files written whole
def test_buffer_is_saved_at_its_fill_and_loaded_at_its_capacity(tmp_path: Path) -> None:
    model = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **TOY | {"buffer_size": 1_000_000})
    model.learn(100)
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    assert (tmp_path / "buffer.pkl").stat().st_size < 200_000  # a full-capacity pickle would be ~150 MB
    other = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **TOY | {"buffer_size": 1_000_000})
    other.load_replay_buffer(tmp_path / "buffer.pkl")
    loaded, saved = other.replay_buffer, model.replay_buffer
    assert loaded.buffer_size == 1_000_000 and loaded.pos == 100 and loaded.saved_at_timesteps == 100
    for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts", "agent_rewards"):
        assert getattr(loaded, name).shape == getattr(saved, name).shape, name
        np.testing.assert_array_equal(getattr(loaded, name)[:200], getattr(saved, name)[:200], err_msg=name)
    other.learn(10, reset_num_timesteps=False)
    assert other.replay_buffer.pos == 110


def test_a_full_ring_buffer_round_trips_and_changes_capacity_oldest_first(tmp_path: Path) -> None:
    model = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **TOY | {"buffer_size": 30})
    model.learn(50)
    buffer = model.replay_buffer
    assert buffer.full and buffer.pos == 20
    model.save_replay_buffer(tmp_path / "ring.pkl")
    model.load_replay_buffer(tmp_path / "ring.pkl")
    np.testing.assert_array_equal(model.replay_buffer.agent_rewards, buffer.agent_rewards)
    grown = buffer.with_capacity(100)
    assert (grown.buffer_size, grown.pos, grown.full) == (100, 30, False)
    expected = np.concatenate([buffer.actions[20:], buffer.actions[:20]])
    np.testing.assert_array_equal(grown.actions[:30], expected)
    with pytest.raises(ValueError, match="holds 30 transitions, more than buffer_size=10"):
        buffer.with_capacity(10)


def test_a_failed_save_leaves_the_previous_file(
    saved_models: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "model.zip"
    shutil.copy(saved_models["hmcd"], target)
    before = target.read_bytes()
    model = HMCD("MlpPolicy", ToyUavEnv(n_uavs=2), **TOY)

    def fail(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(zipfile.ZipFile, "writestr", fail)
    with pytest.raises(OSError, match="disk full"):
        model.save(target)
    assert target.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]


def test_read_pair_verifies_the_manifest(run_copy: Path) -> None:
    pair = read_pair(run_copy / "rl_model_40_steps.zip")
    assert pair.replay_buffer == run_copy / "rl_model_replay_buffer_40_steps.pkl" and pair.num_timesteps == 40
    buffer = run_copy / "rl_model_replay_buffer_40_steps.pkl"
    data = bytearray(buffer.read_bytes())
    data[len(data) // 2] ^= 0xFF  # same size, other content
    buffer.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="SHA-256 mismatch"):
        read_pair(run_copy / "rl_model_40_steps.zip")
    (run_copy / "rl_model_40_steps.manifest.json").write_text("{")
    with pytest.raises(CheckpointError, match="damaged manifest"):
        read_pair(run_copy / "rl_model_40_steps.zip")


def test_a_checkpoint_at_step_n_holds_n_transitions(finished_run: Path) -> None:
    for steps in (20, 40):
        model = HMCD.load(finished_run / f"rl_model_{steps}_steps.zip")
        model.load_replay_buffer(finished_run / f"rl_model_replay_buffer_{steps}_steps.pkl")
        assert model.num_timesteps == steps and model.replay_buffer.size() == steps
        assert model.replay_buffer.saved_at_timesteps == steps


def test_a_changed_newest_buffer_falls_back_to_the_previous_checkpoint(run_copy: Path, capsys: Any) -> None:
    """A same-size bit flip passes the size check; the SHA-256 check skips that checkpoint, with its reason."""
    for name in ("replay_buffer.pkl", "rl_model_replay_buffer_40_steps.pkl"):
        data = bytearray((run_copy / name).read_bytes())
        data[len(data) // 2] ^= 0xFF
        (run_copy / name).write_bytes(bytes(data))
    pair, skipped = newest_complete_pair(run_copy)
    assert pair.model.name == "rl_model_20_steps.zip"
    assert len(skipped) == 2 and all("SHA-256 mismatch" in reason for reason in skipped)
    _resume("-i", str(run_copy))
    printed = capsys.readouterr().out
    assert "Skipping " in printed and "rl_model_replay_buffer_40_steps.pkl: its content differs" in printed
    assert HMCD.load(RUNS / "StarRisUvaa-v0_2" / "StarRisUvaa-v0.zip").num_timesteps == 30


def test_a_checkpoint_without_its_manifest_is_never_used(run_copy: Path) -> None:
    """A save killed before its manifest (the commit record) leaves a model and buffer that look whole."""
    (run_copy / "rl_model_40_steps.manifest.json").unlink()
    (run_copy / "StarRisUvaa-v0.manifest.json").unlink()
    with pytest.raises(CheckpointError, match=r"rl_model_40_steps\.zip: no manifest .*interrupted"):
        _resume("-i", str(run_copy / "rl_model_40_steps.zip"))
    pair, skipped = newest_complete_pair(run_copy)
    assert pair.model.name == "rl_model_20_steps.zip" and len(skipped) == 2
    assert all("no manifest" in reason for reason in skipped)


# --------------------------------------------------------------------------- no code from data
def test_args_yml_is_read_without_running_code(finished_run: Path, tmp_path: Path) -> None:
    args = load_args_yaml(finished_run / "StarRisUvaa-v0" / "args.yml")
    assert args["env_kwargs"] == {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 10} and args["seed"] == 0
    with open(finished_run / "StarRisUvaa-v0" / "args.yml") as handle:
        assert args == dict(yaml.load(handle, Loader=yaml.UnsafeLoader))  # same values as rl_zoo3's own reading
    marker = tmp_path / "pwned"
    evil = tmp_path / "args.yml"
    evil.write_text(f"env_kwargs: !!python/object/apply:os.system ['touch {marker}']\nsize: !!python/tuple [1, 2]\n")
    loaded = load_args_yaml(evil)
    assert not marker.exists() and loaded["size"] == (1, 2) and isinstance(loaded["env_kwargs"], str)
    from experiments.paper_trajectory import saved_env_kwargs

    assert saved_env_kwargs(finished_run / "StarRisUvaa-v0.zip") == args["env_kwargs"]


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('true')",
        "dict(**globals())",
        "nn.Tanh()",
        "open('x')",
        "nn.__dict__",
        "1 + 1",
        "print",
        "[x for x in ()]",
        "dict(a=os.system)",
    ],
)
def test_hyperparameter_strings_are_read_not_run(text: str) -> None:
    from experiments.zoo_config import safe_value

    with pytest.raises(ValueError, match="policy_kwargs"):
        safe_value(text, vars(rl_zoo3.exp_manager), "policy_kwargs")


def test_hyperparameter_strings_keep_rl_zoo3s_forms() -> None:
    from experiments.zoo_config import safe_value

    namespace = vars(rl_zoo3.exp_manager)
    value = safe_value(
        "dict(net_arch=dict(pi=[64], qf=[400, 300]), activation_fn=nn.ReLU, log_std_init=-3)",
        namespace,
        "policy_kwargs",
    )
    assert value == {"net_arch": {"pi": [64], "qf": [400, 300]}, "activation_fn": th.nn.ReLU, "log_std_init": -3}
    assert safe_value("{'n_agents': 2, 'x': (1, nn.Tanh)}", namespace, "k") == {"n_agents": 2, "x": (1, th.nn.Tanh)}
