"""The sweep runner (experiments.sweep) on a local Ray instance, with tiny scenarios (seconds per trial).

- the experiment registry (no Ray);
- a tiny sweep end to end through the Python API: result files equal to ``run_trial``'s in this process
  (bit-identical across processes), the summary, progress lines, TensorBoard run names, Tune's reports,
  and a second run that finds the finished Tune experiment and repeats nothing;
- ``slow``: a trial whose worker is killed with SIGKILL restarts from its checkpoint, and a sweep whose
  driver (with its local Ray) is killed resumes when the command is run again; both end with the result
  files of uninterrupted runs under the same seeds.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from result_fixtures import as_stored, write_experiment

from experiments import sweep, sweep_results, sweep_trainable
from experiments.commands import sweep as sweep_command
from experiments.result_files import read_result
from experiments.result_store import SERIES
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO
from experiments.trial import (
    TrialSpec,
    recorded_hyperparams,
    recorded_scenario,
    resolved_hyperparams,
    resolved_scenario,
    run_trial,
    same_trial,
)

ROOT = Path(__file__).resolve().parent.parent
UNSTABLE = ("train_seconds", "total_seconds", "checkpoint_every", "resumed_at", "series_file")


def stable(result: dict[str, Any]) -> str:
    """The result's reproducible fields, its series at their stored precision (as its files give them)."""
    return json.dumps({k: v for k, v in as_stored(result).items() if k not in UNSTABLE}, sort_keys=True)


def read(path: Path) -> dict[str, Any]:
    """A result file with its sidecar (checked), or another JSON file."""
    return read_result(path) if path.name == "result.json" else dict(json.loads(path.read_text()))


def quick_specs(seeds: tuple[int, ...], timesteps: int, algos: tuple[str, ...] = ("hmcd",)) -> list[TrialSpec]:
    experiment = EXPERIMENTS["convergence"]
    return experiment.specs(
        seeds,
        timesteps,
        algos=list(algos),
        env_kwargs=QUICK_SCENARIO,
        params=QUICK_PARAMS,
        eval_episodes=2,
        eval_every=timesteps // 2,
    )


@pytest.fixture(autouse=True)
def _offline(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("SB3_HMCD_SWEEP_KEY", str(tmp_path / "sweep.key"))  # the storage signing key


# --------------------------------------------------------------------------- registry
def test_every_experiment_builds_its_trials() -> None:
    specs = EXPERIMENTS["convergence"].specs([0, 1], 1000, eval_episodes=3)
    labels = ["hmcd", "masac", "maddpg", "sal", "random", "hover", "toward_ris", "best_scripted"]
    assert [s.label for s in specs[::2]] == labels
    assert len(specs) == 16
    random = specs[-1]
    assert (random.timesteps, random.eval_every, dict(random.hyperparams)) == (0, 0, {})
    assert specs[0].eval_every == 100 and specs[0].run_name == "hmcd_seed0"
    lr = EXPERIMENTS["lr"].specs([0], 500, params={"batch_size": 32})
    references = ["random", "hover", "toward_ris", "best_scripted"]  # once each: they have no learning rate
    assert [s.label for s in lr] == ["hmcd_lr=0.0007", "hmcd_lr=0.003", "hmcd_lr=0.0001", *references]
    assert dict(lr[1].hyperparams) == {"batch_size": 32, "learning_rate": 0.003}
    assert [EXPERIMENTS["lr"].value_of(s) for s in lr] == [7e-4, 3e-3, 1e-4, None, None, None, None]
    uavs = EXPERIMENTS["uav_count_blocked"].specs([0], 100, algos=["maddpg"], values=[4, 8])
    assert [dict(s.env_kwargs) for s in uavs] == [{"n_uavs": n, "direct_blockage_db": 10.0} for n in (4, 8)]
    assert [EXPERIMENTS["uav_count"].value_of(vars(s)) for s in uavs] == [4.0, 8.0]
    ris = EXPERIMENTS["ris_size"].specs([0], 100, algos=["sal"], values=[60, 100])
    assert [(s.label, s.env_kwargs["ris_rows"], s.env_kwargs["ris_cols"]) for s in ris] == [
        ("sal_N_S=60", 6, 10),
        ("sal_N_S=100", 10, 10),
    ]
    assert [EXPERIMENTS["ris_size"].value_of(s) for s in ris] == [60.0, 100.0]
    with pytest.raises(ValueError, match="not a multiple of ris_cols"):
        EXPERIMENTS["ris_size"].specs([0], 100, values=[65])
    tuning = EXPERIMENTS["gamma"].specs([0], 100, algos=["hmcd", "random", "best_scripted"])
    assert [(s.label, s.timesteps, dict(s.hyperparams)) for s in tuning] == [
        ("hmcd_gamma=0.9", 100, {"gamma": 0.9}),
        ("hmcd_gamma=0.99", 100, {"gamma": 0.99}),
        ("hmcd_gamma=0.999", 100, {"gamma": 0.999}),
        ("random", 0, {}),  # a reference has no discount factor: one configuration, no swept value
        ("best_scripted", 0, {}),
    ]
    assert [EXPERIMENTS["gamma"].value_of(s) for s in tuning] == [0.9, 0.99, 0.999, None, None]
    ablation = EXPERIMENTS["ablation"].specs([3], 200)
    assert {s.label: (s.algo, dict(s.hyperparams)) for s in ablation}["hmcd_no_attention"] == (
        "hmcd",
        {"attention": False},
    )
    assert {s.algo for s in ablation} == {"hmcd", "best_scripted", "hover", "toward_ris", "random"}
    controllers = {s.label: s.env_kwargs.get("ris_controller", "atso") for s in ablation}
    assert (controllers["hmcd"], controllers["hmcd_ris_cophase"], controllers["hmcd_ris_fixed"]) == (
        "atso",
        "cophase",
        "fixed",
    )
    with pytest.raises(ValueError, match="ablation variants"):
        EXPERIMENTS["ablation"].specs([0], 100, algos=["nope"])


def test_sweep_paths_names_and_defaults() -> None:
    specs = quick_specs((0, 1), 400)
    assert sweep.fingerprint(specs) == sweep.fingerprint(quick_specs((0, 1), 400)) != sweep.fingerprint(specs[:1])
    expected = Path("r/convergence/hmcd/seed_1/result.json")
    assert sweep_results.result_path(Path("r"), "convergence", specs[1]) == expected
    assert sweep.spec_from_json(json.loads(json.dumps(vars(specs[0]) | {}))) == specs[0]
    assert sweep_trainable.default_checkpoint_every(specs[0]) == 40  # a tenth, on episode boundaries (horizon 20)
    assert sweep_trainable.default_checkpoint_every(TrialSpec("hmcd", 0, 6000)) == 600
    with pytest.raises(SystemExit, match="not a multiple >= 0 of the horizon 20"):
        sweep.run_sweep("convergence", specs, checkpoint_every=30)


def test_a_result_file_of_another_trial_stops_the_sweep_unless_replace(tmp_path: Path) -> None:
    """``--param`` and ``--env`` do not enter the label: a file made without them is not silently replaced."""

    def truth(algo: str, value: float | None) -> dict[str, float]:
        return {"episode_reward": 300.0, "rate_mbps": 4.0, "energy_kj": 120.0}

    (made,) = write_experiment(tmp_path, "convergence", truth, seeds=(0,), algos=["hmcd"])
    same = EXPERIMENTS["convergence"].specs([0], 1000, eval_episodes=4, algos=["hmcd"])
    other = EXPERIMENTS["convergence"].specs([0], 1000, eval_episodes=4, algos=["hmcd"], params={"tau": 0.01})
    assert sweep_results.other_trials(tmp_path, "convergence", same) == []
    assert sweep_results.other_trials(tmp_path, "convergence", other) == [made]
    before = made.read_text()
    with pytest.raises(SystemExit, match=r"(?s)1 result file.*hmcd/seed_0/result.json.*--name.*--replace"):
        sweep.run_sweep("convergence", other, results=tmp_path, storage=str(tmp_path / "tune"))
    assert made.read_text() == before
    with pytest.raises(SystemExit, match="other trials"):  # the same through the command line
        sweep_command.main(
            [
                "convergence",
                "--algos",
                "hmcd",
                "--seeds",
                "0",
                "--timesteps",
                "1000",
                "--eval-episodes",
                "4",
                "--param",
                "tau=0.01",
                "--results",
                str(tmp_path),
                "--storage",
                str(tmp_path / "tune"),
            ]
        )


def test_the_summary_of_the_last_command_covers_every_result_file_of_the_folder(tmp_path: Path) -> None:
    def truth(algo: str, value: float | None) -> dict[str, float]:
        return {"episode_reward": {"hmcd": 300.0, "random": 150.0}[algo], "rate_mbps": 4.0, "energy_kj": 120.0}

    write_experiment(tmp_path, "convergence", truth, seeds=(0, 1, 2), algos=["hmcd"])  # the learners' command
    references = EXPERIMENTS["convergence"].specs([0, 1, 2], 1000, eval_episodes=4, algos=["random"])
    write_experiment(tmp_path, "convergence", truth, seeds=(0, 1, 2), algos=["random"])
    learners_settings, references_settings = {"argv": ["convergence", "--algos", "hmcd"]}, {"argv": ["random"]}
    first = sweep_results.sweep_summary(tmp_path, "convergence", references[:1], "tune/a", learners_settings)
    (tmp_path / "convergence" / "summary.json").write_text(json.dumps(first))
    summary = sweep_results.sweep_summary(tmp_path, "convergence", references, "tune/b", references_settings)
    assert [t["label"] for t in summary["trials"]] == ["random"] * 3  # this command's trials ...
    assert summary["result_files"] == 6 and set(summary["statistics"]) == {"hmcd", "random"}  # ... the folder's
    assert summary["statistics"]["hmcd"]["episode_reward"]["mean"] == pytest.approx(300.0, rel=0.05)
    assert summary["commands"] == [learners_settings, references_settings]
    # the learners' command run again elsewhere (other workers and storage) replaces its first entry
    elsewhere = {"argv": ["convergence", "--workers", "2", "--algos", "hmcd", "--storage=/scratch/tune", "--replace"]}
    (tmp_path / "convergence" / "summary.json").write_text(json.dumps(summary))
    rerun = sweep_results.sweep_summary(tmp_path, "convergence", references, "tune/b", elsewhere)
    portable = {"argv": [word for word in elsewhere["argv"] if not word.startswith("--storage=/")]}  # machine-local
    assert rerun["commands"] == [references_settings, portable]
    elsewhere = portable
    other_seeds = {"argv": ["convergence", "--algos", "hmcd", "--seeds", "3"], "seeds": [3]}
    (tmp_path / "convergence" / "summary.json").write_text(json.dumps(rerun))
    assert sweep_results.sweep_summary(tmp_path, "convergence", references, "tune/b", other_seeds)["commands"] == [
        references_settings,
        elsewhere,
        other_seeds,
    ]
    (tmp_path / "convergence" / "summary.json").write_text("{half-written")  # an unreadable summary
    assert sweep_results.sweep_summary(tmp_path, "convergence", references, "tune/c", {})["commands"] == [{}]


def test_the_wandb_run_is_named_after_algorithm_value_and_seed(tmp_path: Path) -> None:
    spec = EXPERIMENTS["uav_count"].specs([2], 100, algos=["hmcd"], values=[8])[0]
    config = {"experiment": "uav_count", "wandb_project": "hmcd-sweeps"}
    run = sweep_trainable._start_wandb(spec, config, tmp_path)  # offline (WANDB_MODE): nothing leaves the machine
    try:
        assert (run.name, run.group, run.project) == ("hmcd_N_M=8_seed2", "uav_count", "hmcd-sweeps")
        assert run.config["label"] == "hmcd_N_M=8" and run.config["env_kwargs"] == {"n_uavs": 8}
    finally:
        run.finish()
    again = sweep_trainable._start_wandb(spec, config, tmp_path)  # a restarted trial resumes the same run id
    again.finish()
    assert again.id == run.id and len(list((tmp_path / "wandb").glob(f"offline-run-*-{run.id}"))) >= 1


def test_a_resumed_trial_whose_result_file_is_kept_is_reported_again_not_trained(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A driver killed in the seconds between a trial's end and Tune's next experiment snapshot restarts that
    trial on resume; the driver has copied its result into the results tree by then, so the trainable reports
    that file again instead of training from an earlier checkpoint, and the progress line says so."""
    import io
    from dataclasses import asdict
    from types import SimpleNamespace

    from ray import tune

    from experiments.sweep_progress import SweepProgress

    def truth(algo: str, value: float | None) -> dict[str, float]:
        return {"episode_reward": 300.0, "rate_mbps": 4.0, "energy_kj": 120.0}

    (made,) = write_experiment(tmp_path, "convergence", truth, seeds=(0,), algos=["hmcd"])
    kept, missing = EXPERIMENTS["convergence"].specs([0, 1], 1000, eval_episodes=4, algos=["hmcd"])
    (changed,) = EXPERIMENTS["convergence"].specs([0], 1000, eval_episodes=4, algos=["hmcd"], params={"tau": 0.01})
    config = {"experiment": "convergence", "checkpoint_every": 0, "results": str(tmp_path)}
    assert sweep_trainable._result_kept(kept, config) == read_result(made)
    assert sweep_trainable._result_kept(missing, config) is None
    assert sweep_trainable._result_kept(changed, config) is None  # another trial at the same path
    assert sweep_trainable._result_kept(kept, {"experiment": "convergence"}) is None  # a sweep begun before
    reports: list[tuple[dict[str, Any], Any]] = []
    monkeypatch.setattr(tune, "report", lambda metrics, checkpoint=None: reports.append((metrics, checkpoint)))
    monkeypatch.setattr(tune, "get_context", lambda: SimpleNamespace(get_trial_dir=lambda: str(tmp_path)))
    monkeypatch.setattr(sweep_trainable, "run_trial", lambda *args, **kwargs: pytest.fail("trained again"))
    before = made.read_bytes()
    sweep_trainable.trainable({**config, "spec": asdict(kept)})
    ((metrics, checkpoint),) = reports
    assert metrics["finished"] == metrics["restored_final"] == 1 and checkpoint is None
    assert metrics["final_episode_reward"] == read_result(made)["summary"]["episode_reward"]
    assert made.read_bytes() == before
    stream = io.StringIO()
    progress = SweepProgress(tmp_path, "convergence", total=2, stream=stream)
    trials = [SimpleNamespace(config={"spec": asdict(spec)}, status="RUNNING") for spec in (kept, missing)]
    for trial in trials:
        progress.on_trial_start(0, trials, trial)
    progress.on_experiment_end(trials)
    lines = stream.getvalue().splitlines()
    assert lines[0].endswith("hmcd_seed0: finished before the sweep stopped, its result file kept")
    assert lines[1].endswith("hmcd_seed1: running")


# --------------------------------------------------------------------------- a local Ray sweep
def test_a_tiny_local_sweep_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    specs = quick_specs((0, 1), 100, ("hmcd", "random"))
    results, storage = tmp_path / "results", str(tmp_path / "tune")
    summary = sweep.run_sweep(
        "convergence",
        specs,
        results=results,
        storage=storage,
        workers=2,
        checkpoint_every=40,
        settings={"note": "test"},
    )
    printed = capsys.readouterr().out
    for spec in specs:
        assert f"{spec.run_name}: running" in printed and f"{spec.run_name}: finished" in printed
    # same numbers as the trial run in this process, one learn call, no checkpoint
    reference = run_trial(specs[0])
    swept = read(sweep_results.result_path(results, "convergence", specs[0]))
    assert stable(swept) == stable(reference) and swept["checkpoint_every"] == 40
    assert swept["commit"] and swept["train_seconds"] > 0 and len(swept["curve"]) == 2
    assert summary["settings"] == {"note": "test"} and summary["wall_seconds"] > 0
    assert [t["status"] for t in summary["trials"]] == ["finished"] * 4
    assert set(summary["statistics"]) == {"hmcd", "random"} and summary["statistics"]["hmcd"]["seeds"] == [0, 1]
    assert read(results / "convergence" / "summary.json")["trials"][0]["result"] == "hmcd/seed_0/result.json"
    assert summary["tune_experiment"] == f"convergence-{sweep.fingerprint(specs)}"  # a name, not a path
    trial_dir = next((Path(storage) / summary["tune_experiment"]).glob("hmcd_seed0_*"))
    assert (trial_dir / "tensorboard" / "hmcd_seed0_1").is_dir()  # the run is named after algo, value, seed
    reports = [json.loads(line) for line in (trial_dir / "result.json").read_text().splitlines()]
    assert [r["timesteps"] for r in reports if "finished" not in r] == [40, 50, 80, 100]  # checkpoints, curve
    assert (
        reports[-1]["finished"] == 1 and reports[-1]["final_episode_reward"] == reference["summary"]["episode_reward"]
    )
    # the same command again: the Tune experiment is found finished, no trial runs again; a result file lost
    # or damaged since is recovered from its trial's final Tune checkpoint
    digests = {p: hashlib.sha1(p.read_bytes()).hexdigest() for p in results.rglob("seed_*/*")}
    lost, damaged = (sweep_results.result_path(results, "convergence", spec) for spec in specs[:2])
    lost.unlink()
    (lost.parent / SERIES).unlink()
    damaged.write_bytes(damaged.read_bytes()[:1000])
    sweep.run_sweep("convergence", specs, results=results, storage=storage, workers=2, checkpoint_every=40)
    again = capsys.readouterr().out
    assert "resuming the sweep" in again and "running" not in again
    assert f"recovered {lost} from the Tune checkpoint" in again and f"recovered {damaged} from" in again
    assert {p: hashlib.sha1(p.read_bytes()).hexdigest() for p in results.rglob("seed_*/*")} == digests


# --------------------------------------------------------------------------- faults (slow)
SLOW_ARGS = [
    "convergence",
    "--quick",
    "--algos",
    "hmcd",
    "--seeds",
    "0",
    "1",
    "--timesteps",
    "400",
    "--checkpoint-every",
    "100",
    "--eval-every",
    "200",
    "--eval-episodes",
    "2",
]


@pytest.fixture(scope="module")
def references() -> dict[int, dict[str, Any]]:
    """Uninterrupted results of the two slow-test trials (in this process, one learn call each)."""
    specs = EXPERIMENTS["convergence"].specs(
        [0, 1], 400, algos=["hmcd"], env_kwargs=QUICK_SCENARIO, params=QUICK_PARAMS, eval_episodes=2, eval_every=200
    )
    return {spec.seed: run_trial(spec) for spec in specs}


@pytest.fixture
def command(tmp_path: Path) -> Iterator[Any]:
    """Start the sweep command in its own process group; kill that group afterwards if it is still there."""
    groups: list[int] = []

    def start(*extra: str, log: str = "log") -> subprocess.Popen[bytes]:
        args = [
            sys.executable,
            "-m",
            "experiments",
            "sweep",
            *SLOW_ARGS,
            "--results",
            str(tmp_path / "results"),
            "--storage",
            str(tmp_path / "tune"),
            *extra,
        ]
        process = subprocess.Popen(
            args,
            cwd=ROOT,
            stdout=open(tmp_path / log, "wb"),  # noqa: SIM115
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        groups.append(process.pid)
        return process

    yield start
    for group in groups:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(group, signal.SIGKILL)  # the local Ray the command started lives in its group


def wait_for(condition: Any, timeout: float = 240.0) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError("timed out")


def tune_reports(tmp_path: Path, run_name: str) -> list[dict[str, Any]]:
    """Tune's per-trial result.json lines (one per report, with the worker's pid) of one trial."""
    lines = []
    for path in (tmp_path / "tune").glob(f"*/{run_name}_*/result.json"):
        lines += [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return lines


def snapshot_names_a_checkpoint(tmp_path: Path, run_name: str) -> bool:
    """Whether Tune's newest experiment snapshot names a checkpoint of the trial (its checkpoint manager is a
    hex-encoded pickle in the JSON, holding the checkpoint's path)."""
    snapshots = sorted((tmp_path / "tune").glob("*/experiment_state-*.json"), key=lambda path: path.stat().st_mtime)
    if not snapshots:
        return False
    try:
        state = json.loads(snapshots[-1].read_text())
    except (OSError, json.JSONDecodeError):  # being written
        return False
    for _, metadata in state["trial_data"]:
        manager = (
            json.loads(metadata)["checkpoint_manager"] if isinstance(metadata, str) else metadata["checkpoint_manager"]
        )
        data = bytes.fromhex(manager["value"])
        if re.search(rf"{run_name}_[0-9a-f_]+/checkpoint_\d+".encode(), data):
            return True
    return False


def check_results(tmp_path: Path, references: dict[int, dict[str, Any]]) -> dict[int, dict[str, Any]]:
    found = {s: read(tmp_path / "results" / "convergence" / "hmcd" / f"seed_{s}" / "result.json") for s in (0, 1)}
    for seed, result in found.items():
        assert stable(result) == stable(references[seed]), f"seed {seed} differs from the uninterrupted run"
    return found


@pytest.mark.slow
def test_a_trial_whose_worker_is_killed_restarts_from_its_checkpoint(
    tmp_path: Path, command: Any, references: dict[int, dict[str, Any]]
) -> None:
    process = command("--workers", "2", "--max-failures", "2")
    checkpointed = wait_for(
        lambda: [r for r in tune_reports(tmp_path, "hmcd_seed0") if r["timesteps"] >= 100 and "finished" not in r]
    )
    os.kill(checkpointed[0]["pid"], signal.SIGKILL)  # the Ray worker running hmcd_seed0
    assert process.wait(timeout=300) == 0
    log = (tmp_path / "log").read_text()
    assert "hmcd_seed0: failed (1 so far), restarting from its checkpoint" in log
    found = check_results(tmp_path, references)
    assert found[0]["resumed_at"] and found[0]["resumed_at"][0] >= 100 and found[1]["resumed_at"] == []


@pytest.mark.slow
def test_a_killed_sweep_resumes_without_repeating_finished_trials(
    tmp_path: Path, command: Any, references: dict[int, dict[str, Any]]
) -> None:
    first = command("--workers", "1")
    done = tmp_path / "results" / "convergence" / "hmcd" / "seed_0" / "result.json"
    wait_for(lambda: done.is_file() and any(r["timesteps"] >= 100 for r in tune_reports(tmp_path, "hmcd_seed1")))
    wait_for(lambda: snapshot_names_a_checkpoint(tmp_path, "hmcd_seed1"))  # a resume can start from it
    os.killpg(first.pid, signal.SIGKILL)  # the driver and the local Ray it started, at once
    first.wait(timeout=60)
    before = done.read_bytes()
    second = command("--workers", "1", log="log2")
    assert second.wait(timeout=300) == 0
    log = (tmp_path / "log2").read_text()
    assert "resuming the sweep" in log and "hmcd_seed0: running" not in log and "hmcd_seed1: finished" in log
    assert done.read_bytes() == before  # the finished trial was neither rerun nor rewritten
    found = check_results(tmp_path, references)
    assert found[1]["resumed_at"] and found[1]["resumed_at"][0] >= 100


def test_a_result_file_matches_a_trial_by_its_resolved_scenario() -> None:
    """The sweep skips a trial only for a result file of the same trial: the scenario is compared after
    resolving the overrides, field by field with the whole scenario the file records."""
    spec = EXPERIMENTS["convergence"].specs([0], 1000, algos=["masac"])[0]
    assert dict(spec.env_kwargs) == {}
    spelled = TrialSpec(**{**vars(spec), "env_kwargs": {"area_constraint": "geofence"}})
    recorded = {
        "spec": json.loads(json.dumps(vars(spelled))),
        "scenario": resolved_scenario(spelled.env_kwargs),
        "hyperparams": resolved_hyperparams(spelled),
    }
    assert same_trial(recorded, spec) and same_trial(recorded, spelled)
    penalty = EXPERIMENTS["convergence_penalty"].specs([0], 1000, algos=["masac"])[0]
    assert not same_trial(recorded, penalty)
    made_under_penalty = {**recorded, "scenario": resolved_scenario(penalty.env_kwargs)}
    assert same_trial(made_under_penalty, penalty) and not same_trial(made_under_penalty, spec)
    longer = TrialSpec(**{**vars(spec), "timesteps": 2000})
    assert not same_trial(recorded, longer)
    assert recorded_scenario(recorded) == resolved_scenario({})


def test_a_result_file_of_another_zoo_configuration_is_another_trial() -> None:
    """A file records the resolved zoo configuration it trained with; when a zoo default changes (a new
    ``net_arch`` in hmcd.yml, say) the sweep trains again instead of taking the old file for the new trial,
    and a recorded configuration without a key that the zoo config has today is another trial too."""
    spec = EXPERIMENTS["convergence"].specs([0], 1000, algos=["hmcd"])[0]
    base = {"spec": json.loads(json.dumps(vars(spec))), "scenario": resolved_scenario(spec.env_kwargs)}
    assert resolved_hyperparams(spec)["gamma"] == 0.9 and "n_timesteps" not in resolved_hyperparams(spec)
    assert same_trial({**base, "hyperparams": resolved_hyperparams(spec)}, spec)
    assert resolved_hyperparams(spec)["velocity_transition_fraction"] == 0.12
    earlier = TrialSpec(**{**vars(spec), "hyperparams": {"velocity_transition_fraction": 1, "clip_target_q": False}})
    trained_earlier = {**base, "hyperparams": resolved_hyperparams(earlier)}
    assert recorded_hyperparams(trained_earlier)["velocity_transition_fraction"] == 1
    assert same_trial(trained_earlier, earlier) and not same_trial(trained_earlier, spec)
    recorded = {**resolved_hyperparams(spec)}
    del recorded["velocity_transition_fraction"]
    without_key = {**base, "hyperparams": recorded}
    whole_run = TrialSpec(**{**vars(spec), "hyperparams": {"velocity_transition_fraction": 1}})
    assert not same_trial(without_key, spec) and not same_trial(without_key, whole_run)  # nothing filled in
    changed = {**resolved_hyperparams(spec), "policy_kwargs": "dict(net_arch=[256, 256])"}
    assert not same_trial({**base, "hyperparams": changed}, spec)
    reference = EXPERIMENTS["convergence"].specs([0], 1000, algos=["toward_ris"])[0]
    assert resolved_hyperparams(reference) == {}


def test_the_summary_s_execution_options_are_options_of_the_sweep_command() -> None:
    from experiments.sweep_results import EXECUTION_FLAGS, EXECUTION_OPTIONS

    actions = {option: action for action in sweep_command.build_parser()._actions for option in action.option_strings}
    assert all(actions[option].nargs is None and actions[option].const is None for option in EXECUTION_OPTIONS)
    assert all(actions[flag].nargs == 0 for flag in EXECUTION_FLAGS)  # store_true: no value to skip
