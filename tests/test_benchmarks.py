"""The benchmark suite's env part runs on a tiny config and writes results of the documented schema.

No timed assertions: the figures depend on the machine and its load; only the layout is checked.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks import run_all
from benchmarks.report import _section as report_section
from benchmarks.report import render

ROOT = Path(__file__).resolve().parent.parent
#: The environment of a fresh clone's `make test`: the scripts must find the project without a PYTHONPATH.
BARE = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}

TINY = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
TINY_PLAN = {
    "env_steps": 40,
    "env_repeats": 2,
    "reference_steps": 20,
    "atso_slots": 4,
    "atso_reference_slots": 2,
    "atso_repeats": 1,
    "naive_repeats": 1,
    "breakdown_calls": 5,
    "breakdown_repeats": 2,
    "scaling_n_uavs": [1, 2],
    "scaling_n_elements": [60, 100],
    "scaling_steps": 10,
    "scaling_repeats": 1,
    "scaling_full_grid": False,
    "scaling_candidates": [1, 3],
}


@pytest.fixture(scope="module")
def results() -> dict:
    return run_all.run(
        ("env", "breakdown", "atso", "naive", "scaling"),
        quick=True,
        overrides=TINY,
        plan=TINY_PLAN,
        progress=lambda line: None,
    )


def test_quick_env_part_has_the_schema(results: dict) -> None:
    run_all.validate(results)
    assert results["schema_version"] == run_all.SCHEMA_VERSION
    assert results["machine"]["cores"] >= 1 and results["machine"]["node"] == results["machine"]["node"].strip()
    assert set(results["sections"]) == {"env", "breakdown", "atso", "naive", "scaling"}
    assert all(section["status"] == "ok" for section in results["sections"].values()), results["sections"]
    env = results["sections"]["env"]
    for case in ("atso", "cophase", "fixed", "atso_exact_array", "atso_residual_best_scripted", "atso_reference_path"):
        rates = env[case]["steps_per_s"]
        assert rates["median"] > 0 and len(rates["repeats"]) == TINY_PLAN["env_repeats"]
    assert env["residual_over_plain"] > 0
    assert set(results["sections"]["breakdown"]["us_min"]) == set(results["sections"]["breakdown"]["us_median"])
    atso = results["sections"]["atso"]
    assert atso["agreement"]["same_choices"] == atso["agreement"]["slots"]
    naive = results["sections"]["naive"]
    assert naive["checks"]["compact_swarm"]["rate_rel_diff"] < 1e-6  # the naive step computes the env's slot
    assert naive["check_passed"]
    scaling = results["sections"]["scaling"]
    assert {(p["n_uavs"], p["n_elements"]) for p in scaling["points"]} == {(1, 60), (2, 60), (1, 100)}
    names = {goal["section"] for goal in results["goals"]}
    assert {"env", "naive", "learner", "flops", "scaling"} <= names
    for goal in results["goals"]:
        assert (goal["measured"] is None) == (goal["met"] is None)


def test_results_are_written_as_json_and_markdown(results: dict, tmp_path: Path) -> None:
    json_path, md_path = run_all.write(results, tmp_path)
    assert json_path.name == f"{results['date']}-quick.json" and md_path.suffix == ".md"
    loaded = json.loads(json_path.read_text())
    run_all.validate(loaded)
    text = md_path.read_text()
    assert text == render(loaded)
    for heading in (
        "## Goals",
        "## Env throughput",
        "## Where an env step",
        "## ATSO per slot",
        "## Naive step",
        "## Env step scaling",
    ):
        assert heading in text
    assert results["machine"]["node"] in text


def test_validate_rejects_a_broken_layout(results: dict) -> None:
    broken = {**results, "machine": {**results["machine"], "cores": "two"}}
    with pytest.raises(ValueError, match="cores"):
        run_all.validate(broken)
    with pytest.raises(ValueError, match="unknown sections"):
        run_all.run(("no-such-section",), progress=lambda line: None)


def test_learner_sections_time_every_registered_learner() -> None:
    """bench_learner's learners are the registry's (experiments.algorithms), and the suite's sections time them."""
    from benchmarks import bench_learner
    from experiments.algorithms import LABELS, LEARNERS

    assert list(bench_learner.LEARNERS) == [LABELS[name] for name in LEARNERS]
    section = bench_learner.learner_section(2, 8, 4, 1, 1, 1, 0)
    assert section["status"] == "ok" and section["errors"] == {}
    assert set(section["learners"]) == {"SAC", *bench_learner.LEARNERS}
    flops = bench_learner.flops_section(section, {"gflops": 1.0}, 4)
    assert flops["status"] == "ok" and flops["HMCD"]["flops_per_step"] > 0
    assert bench_learner.flops_section({"status": "error"}, {"gflops": 1.0}, 4)["status"] == "skipped"


def test_training_throughput_script_runs() -> None:
    """benchmarks/bench_training.py end to end with a tiny budget (one fresh process per thread count)."""
    command = [sys.executable, "-m", "benchmarks.bench_training", "--threads", "1", "--slots", "3", "--warmup", "6"]
    out = subprocess.run(command, check=True, capture_output=True, text=True, timeout=300, cwd=ROOT, env=BARE).stdout
    assert "1 torch thread(s):" in out and float(out.split()[-2]) > 0


def test_learner_benchmark_prints_every_learner_with_consistent_rates() -> None:
    """benchmarks/bench_learner.py end to end at tiny sizes: one row per learner, updates/s = 1000 / ms."""
    command = [sys.executable, "-m", "benchmarks.bench_learner", "--n-agents", "2", "--hidden", "16", "--batch", "16"]
    command += ["--rounds", "2", "--steps", "2", "--warmup", "1", "--threads", "1"]
    out = subprocess.run(command, check=True, capture_output=True, text=True, timeout=300, cwd=ROOT, env=BARE).stdout
    learners = {"SAC", "HMCD", "MASAC", "MADDPG", "SAL"}
    table = [line.split() for line in out.splitlines()]
    rows = {fields[0]: fields[1:] for fields in table if len(fields) == 6 and fields[0] in learners}
    assert set(rows) == learners
    for median_ms, _min_ms, updates_per_s, _ratio, _ratio_min in rows.values():
        assert float(updates_per_s) == pytest.approx(1e3 / float(median_ms), rel=0.01)
    assert float(rows["SAC"][3]) == 1.0
    assert "HMCD / SAC =" in out


def _run_sweep_benchmark(*flags: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "benchmarks.bench_sweep", *flags]
    return subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=Path(run_all.__file__).parents[1])


def test_sweep_benchmark_rejects_a_non_positive_worker_count() -> None:
    """A bad flag fails before any Ray start, naming the flags."""
    completed = _run_sweep_benchmark("--workers", "0", "2")
    assert completed.returncode == 2 and "--workers" in completed.stderr and "must be positive" in completed.stderr


@pytest.mark.slow
def test_sweep_benchmark_compares_worker_counts_on_identical_results() -> None:
    """benchmarks/bench_sweep.py end to end: a 2-trial sweep with 1 and 2 workers, the same rewards, a ratio."""
    completed = _run_sweep_benchmark("--seeds", "2", "--timesteps", "40", "--checkpoint-every", "20", "--repeats", "1")
    assert completed.returncode == 0, completed.stderr[-2000:]
    lines = completed.stdout.splitlines()
    assert any(line.startswith("1 worker(s): median") and "speed-up 1.00x" in line for line in lines)
    speed_up = next(line for line in lines if line.startswith("2 worker(s): median")).split("speed-up ")[1]
    assert float(speed_up.split("x")[0]) > 0
    assert "every run gave the same rewards" in completed.stdout


def test_training_section_times_every_learner_at_its_shipped_configuration() -> None:
    """The suite's training section: SAC and every learner, with the zoo files' hidden sizes, and rates > 0."""
    from benchmarks import bench_learner, bench_training

    section = bench_training.training_section(list(bench_learner.LEARNERS), 2, 1, 1, 1)
    assert section["status"] == "ok" and section["errors"] == {}
    assert set(section["learners"]) == {"SAC", *bench_learner.LEARNERS}
    for entry in section["learners"].values():
        assert entry["net_arch"] == [64, 64]  # what zoo_configs/*.yml ship
        assert entry["slots_per_s"] > 0 and entry["slots_per_cpu_s"] > 0
    assert section["learners"]["SAC"]["x_sac_rate"] == 1.0
    table = "\n".join(report_section("training", section))
    assert all(f"| {name} | [64, 64] |" in table for name in section["learners"])


def _run_ab(*flags: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "benchmarks.bench_ab", *flags]
    return subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=Path(run_all.__file__).parents[1])


def test_ab_benchmark_rejects_bad_flags() -> None:
    """bench_ab needs a baseline tree and positive counts, and says so before starting any run."""
    assert "--baseline-tree is required" in _run_ab("--algo", "hmcd").stderr
    completed = _run_ab("--baseline-tree", ".", "--slots", "0")
    assert completed.returncode == 2 and "--slots and --repeats must be positive" in completed.stderr
    completed = _run_ab("--baseline-tree", ".", "--candidate-params", "no_equals_sign")
    assert completed.returncode != 0 and "is not KEY=VALUE" in completed.stderr


def _older_tree(root: Path, repo: Path) -> Path:
    """A checkout of another shape: this tree's learner and env, but an ``experiments`` package without the
    helpers the benchmark's parent process imports (as in c600649, the issue's baseline)."""
    shutil.copytree(repo / "sb3_hmcd", root / "sb3_hmcd", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("envs", "zoo_configs"):
        (root / name).symlink_to(repo / name)
    (root / "experiments").mkdir()
    for name in ("__init__.py", "cli.py"):
        (root / "experiments" / name).write_text('"""An older experiments package."""\n')
    return root


def test_ab_benchmark_compares_two_trees_in_fresh_processes(tmp_path: Path) -> None:
    """bench_ab end to end (tiny budget) against an older-shaped tree: both trees measured, a ratio printed."""
    repo = Path(run_all.__file__).parents[1]
    small = ["learning_starts=256", "buffer_size=1000"]
    completed = _run_ab(
        "--baseline-tree", str(_older_tree(tmp_path, repo)), "--algo", "masac", "--slots", "2", "--warmup", "0",
        "--repeats", "2", "--baseline-params", *small, "--candidate-params", *small,
    )  # fmt: skip
    assert completed.returncode == 0, completed.stderr[-2000:]
    lines = completed.stdout.splitlines()
    assert sum(line.startswith("repeat ") for line in lines) == 4
    assert any(line.startswith("old: slots/CPU-s median") for line in lines)
    assert "new / old slots per CPU-second: median" in completed.stdout


def _run_cores(*flags: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "benchmarks.bench_cores", *flags]
    return subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=Path(run_all.__file__).parents[1])


def test_cores_benchmark_rejects_bad_flags() -> None:
    """bench_cores compares 1 process with 2 or more, needs positive counts and a zoo config, before any run."""
    completed = _run_cores("--processes", "1")
    assert completed.returncode == 2 and "--processes must be at least 2" in completed.stderr
    assert "--algo: no zoo_configs/nope.yml" in _run_cores("--algo", "nope").stderr
    assert "is not KEY=VALUE" in _run_cores("--params", "no_equals_sign").stderr


def test_cores_benchmark_runs_one_alone_and_two_at_once() -> None:
    """bench_cores end to end (tiny budget): a process alone and two at once per round, the ratio printed."""
    completed = _run_cores(
        "--algo", "masac", "--slots", "2", "--warmup", "0", "--repeats", "1",
        "--params", "learning_starts=256", "buffer_size=1000",
    )  # fmt: skip
    assert completed.returncode == 0, completed.stderr[-2000:]
    lines = completed.stdout.splitlines()
    rounds = [line.split(":")[0] for line in lines if line.startswith("repeat ")]
    assert rounds == ["repeat 0, 1 alone", "repeat 0, 2 at once"]
    ratio = next(line for line in lines if line.startswith("2 at once: median"))
    assert "throughput ratio" in ratio and float(ratio.split("throughput ratio ")[1].split("x")[0]) > 0


def test_torchrl_benchmark_rejects_bad_flags() -> None:
    """bench_torchrl needs positive counts and says so before it imports TorchRL (not a dependency of the project)."""
    command = [sys.executable, "-m", "benchmarks.bench_torchrl", "--rounds", "0"]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert completed.returncode == 2 and "--rounds must be positive" in completed.stderr
