"""Result files are checked where they are read (experiments.result_files): the report, the sweep's resume
check and its summary. Each damaged, foreign or inconsistent file gets an error naming it (and the field, or
the other file), or is left out with a warning where the command can go on. No Ray here."""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from result_fixtures import as_stored, copy_result, edit, whole_result, write_experiment

from experiments import report, result_files, result_store, sweep_results
from experiments.result_files import ResultFileError, load_experiment, read_result
from experiments.result_store import SERIES
from experiments.sweep_specs import EXPERIMENTS


def truth(algo: str, value: float | None) -> dict[str, float]:
    return {"episode_reward": {"hmcd": 300.0, "random": 150.0}.get(algo, 200.0), "rate_mbps": 4.0, "energy_kj": 120.0}


@pytest.fixture
def files(tmp_path: Path) -> list[Path]:
    """convergence: hmcd and random, seeds 0-2 (the sweep's layout and format)."""
    return write_experiment(tmp_path / "results", "convergence", truth, seeds=(0, 1, 2), algos=["hmcd", "random"])


def set_reward(value: Any) -> Callable[[dict[str, Any]], None]:
    def change(data: dict[str, Any]) -> None:
        data["episodes"][1]["episode_reward"] = value

    return change


#: (damage, the problem the error must name). The file is convergence/hmcd/seed_0/result.json.
DAMAGES: dict[str, tuple[Callable[[Path], None], str]] = {
    "truncated": (lambda p: p.write_bytes(p.read_bytes()[:1500]), r"not valid JSON: .* \(truncated\?\)"),
    "empty": (lambda p: p.write_bytes(b""), "empty file"),
    "binary": (lambda p: p.write_bytes(bytes(range(256)) * 4), r"not UTF-8 text \(binary or damaged at byte 128\)"),
    "a JSON list": (lambda p: p.write_text("[1, 2]"), "a JSON list, not an object"),
    "no spec": (lambda p: edit(p, lambda d: d.pop("spec")), "no 'spec' object"),
    "inf summary": (lambda p: edit(p, lambda d: d["summary"].update(rate_mbps=-1e999)), r"summary\.rate_mbps is -inf"),
    "empty history": (
        lambda p: edit(p, lambda d: d.update(history=[])),
        "empty history in series.json.xz: a learner trained for 1000",
    ),
    "label not its spec's": (lambda p: edit(p, lambda d: d.update(label="masac")), "label 'masac' is not its spec's"),
    "unknown algorithm": (
        lambda p: edit(p, lambda d: d["spec"].update(algo="ppo")),
        "spec is not a trial spec .*algo must be one of",
    ),
    "scenario without a field": (
        lambda p: edit(p, lambda d: d["scenario"].pop("separation_constraint")),
        "scenario has no separation_constraint .*results-format PATH",
    ),
    "no hyperparams": (lambda p: edit(p, lambda d: d.pop("hyperparams")), "no 'hyperparams' .*results-format PATH"),
    "spec without eval_seed_start": (
        lambda p: edit(p, lambda d: d["spec"].pop("eval_seed_start")),
        "spec has no eval_seed_start .*results-format PATH",
    ),
    "inline history (older format)": (
        lambda p: p.write_text(json.dumps(whole_result(p))),
        "an inline 'history' .*series.json.xz; convert it with python -m experiments results-format PATH",
    ),
}


def flip_a_byte(path: Path) -> None:
    sidecar = path.parent / SERIES
    raw = bytearray(sidecar.read_bytes())
    raw[40] ^= 1
    sidecar.write_bytes(bytes(raw))


def not_xz(path: Path) -> None:
    """A sidecar of other bytes, recorded with their SHA-256: the hash passes, the content does not."""
    (path.parent / SERIES).write_bytes(b'{"history": []}')
    edit_record = json.loads(path.read_text())
    edit_record["series_file"]["sha256"] = hashlib.sha256(b'{"history": []}').hexdigest()
    path.write_text(json.dumps(edit_record))


#: (damage, the problem the error must name) in the sidecar, which it names.
SIDECAR_DAMAGES: dict[str, tuple[Callable[[Path], None], str]] = {
    "missing": (lambda p: (p.parent / SERIES).unlink(), r"missing \(the series that result.json records"),
    "a flipped byte": (flip_a_byte, "damaged or replaced: SHA-256 [0-9a-f]{64}, not the [0-9a-f]{64} that result.json"),
    "another trial's": (
        lambda p: shutil.copy(p.parents[1] / "seed_1" / SERIES, p.parent / SERIES),
        "damaged or replaced: SHA-256",
    ),
    "not xz": (not_xz, "not xz-compressed JSON"),
    "string reward": (lambda p: edit(p, set_reward("300.0")), r"episodes\[1\]\.episode_reward is '300.0' \(str\)"),
    "NaN reward": (lambda p: edit(p, set_reward(float("nan"))), r"episodes\[1\]\.episode_reward is nan"),
    "no episodes": (lambda p: edit(p, lambda d: d.update(episodes=[])), "no evaluation episodes"),
    "episode without a metric": (
        lambda p: edit(p, lambda d: d["episodes"][0].pop("qos_rate")),
        r"episodes\[0\] has no qos_rate",
    ),
    "inf in history": (
        lambda p: edit(p, lambda d: d["history"][2].update(episode_reward=float("inf"))),
        r"history\[2\]\.episode_reward is inf",
    ),
    "NaN track": (
        lambda p: edit(p, lambda d: d["tracks"]["uav_positions"][0][0].__setitem__(0, float("nan"))),
        r"tracks\.uav_positions must be a finite",
    ),
}


@pytest.mark.parametrize(
    ("damage", "in_sidecar"), [*((d, False) for d in sorted(DAMAGES)), *((d, True) for d in sorted(SIDECAR_DAMAGES))]
)
def test_a_damaged_file_is_named_with_its_problem(files: list[Path], damage: str, in_sidecar: bool) -> None:
    """Each damage is named with the file at fault: the episodes, curve, history and tracks live in
    ``series.json.xz`` beside ``result.json``, so a missing, changed or replaced sidecar, or a wrong number
    inside it, names the sidecar; nothing reaches results.md."""
    path = files[0]
    assert path.parts[-3:] == ("hmcd", "seed_0", "result.json")
    named = path.parent / SERIES if in_sidecar else path
    apply, problem = (SIDECAR_DAMAGES if in_sidecar else DAMAGES)[damage]
    apply(path)
    with pytest.raises(ResultFileError, match=f"^{named}: {problem}") as error:
        read_result(path)
    assert error.value.problems[0][0] == named
    # the report stops, naming the file; nothing reaches results.md
    docs = path.parents[4] / "docs"
    with pytest.raises(SystemExit, match=f"(?s)fix or remove:\n{named}: {problem}"):
        report.build_report(path.parents[3], docs)
    assert not (docs / "results.md").exists()


def test_the_sidecar_is_written_first_and_the_same_result_gives_the_same_bytes(files: list[Path]) -> None:
    path = files[0]
    result = read_result(path)
    assert len(result["history"]) == 10 and result["tracks"]["uav_positions"]
    before = {name: (path.parent / name).read_bytes() for name in ("result.json", SERIES)}
    sidecar = path.parent / SERIES
    assert hashlib.sha256(before[SERIES]).hexdigest() == json.loads(before["result.json"])["series_file"]["sha256"]
    assert "history" not in json.loads(before["result.json"]) and "tracks" not in json.loads(before["result.json"])
    stamps = {name: (path.parent / name).stat().st_mtime_ns for name in before}
    result_store.write_result(path, result)  # rewriting changes no byte, and touches no file
    assert {name: (path.parent / name).read_bytes() for name in before} == before
    assert {name: (path.parent / name).stat().st_mtime_ns for name in before} == stamps
    sidecar.unlink()
    result["history"][0]["episode_reward"] += 1.0
    written: list[str] = []
    real = result_store.atomic_file

    def recording(target: Path) -> Any:
        written.append(Path(target).name)
        return real(target)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(result_store, "atomic_file", recording)
        result_store.write_result(path, result)
    assert written == [SERIES, "result.json"]  # never a result.json pointing to a missing sidecar
    assert read_result(path)["history"][0]["episode_reward"] == as_stored(result)["history"][0]["episode_reward"]


def test_every_committed_result_file_passes() -> None:
    """No false alarm on the repository's own results (every experiment folder the report reads)."""
    root = Path(__file__).resolve().parent.parent / "results"
    loaded = result_files.load_experiments(root, EXPERIMENTS)
    assert sum(len(v) for v in loaded.values()) == len(
        [p for name in EXPERIMENTS for p in (root / name).glob("*/seed_*/result.json")]
    )


def test_a_duplicated_seed_is_refused_naming_both_files(files: list[Path]) -> None:
    seed_0, seed_1 = files[0], files[1]
    copy_result(seed_0, seed_1)  # seed 0's file also filed as seed 1
    with pytest.raises(ResultFileError, match=f"^{seed_1}: duplicate of {seed_0} \\(hmcd, seed 0\\)$"):
        load_experiment(seed_0.parents[2])


def test_a_4_uav_file_among_8_uav_ones_is_refused_naming_both_files(files: list[Path]) -> None:
    def four_uavs(data: dict[str, Any]) -> None:
        data["scenario"]["n_uavs"] = 4
        data["spec"]["env_kwargs"] = {"n_uavs": 4}

    edit(files[2], four_uavs)
    with pytest.raises(ResultFileError, match=f"^{files[2]}: scenario differs from {files[0]}: n_uavs 4 vs 8$"):
        load_experiment(files[0].parents[2])


def test_another_budget_or_zoo_configuration_within_a_configuration_is_refused(files: list[Path]) -> None:
    edit(files[1], lambda d: d["spec"].update(timesteps=2000))
    edit(files[2], lambda d: d["hyperparams"].update(tau=0.5))
    with pytest.raises(ResultFileError) as error:
        load_experiment(files[0].parents[2])
    assert [(path, problem.split(":")[0]) for path, problem in error.value.problems] == [
        (files[1], f"budget and evaluation differs from {files[0]}"),
        (files[2], f"hyperparameters differs from {files[0]}"),
    ]


def test_held_out_runs_of_a_label_are_a_configuration_of_their_own(files: list[Path]) -> None:
    """Held-out seeds (evaluated from env seed 200000) at another budget beside the tuning seeds are fine;
    a second budget inside the held-out set is still refused."""
    root = files[0].parents[2]
    held_out = write_experiment(
        root.parent, "convergence", truth, seeds=(100, 101), algos=["hmcd"], timesteps=2000, eval_seed_start=200_000
    )
    assert len(load_experiment(root).files) == len(files) + 2
    edit(held_out[1], lambda d: d["spec"].update(timesteps=3000))
    with pytest.raises(ResultFileError) as error:
        load_experiment(root)
    assert [(path, problem.split(":")[0]) for path, problem in error.value.problems] == [
        (held_out[1], f"budget and evaluation differs from {held_out[0]}")
    ]


def test_a_foreign_label_or_scenario_is_refused(tmp_path: Path) -> None:
    # a uav_count file copied into convergence (its own label folder): not a convergence configuration
    (made, *_) = write_experiment(tmp_path, "uav_count", truth, seeds=(0,), algos=["hmcd"], values=[8])
    foreign = tmp_path / "convergence" / made.parent.parent.name / "seed_0" / "result.json"
    copy_result(made, foreign)
    with pytest.raises(ResultFileError, match="label 'hmcd_N_M=8' is foreign to convergence"):
        load_experiment(tmp_path / "convergence")
    # a default-scenario file among uav_count_blocked's (which fixes direct_blockage_db=10)
    blocked = tmp_path / "uav_count_blocked" / made.parent.parent.name / "seed_0" / "result.json"
    copy_result(made, blocked)
    with pytest.raises(ResultFileError, match=r"uav_count_blocked fixes direct_blockage_db 10.0 vs 0.0"):
        load_experiment(tmp_path / "uav_count_blocked")
    # a file under another trial's folder
    moved = tmp_path / "uav_count" / "hmcd_N_M=8" / "seed_5" / "result.json"
    copy_result(made, moved, move=True)
    with pytest.raises(ResultFileError, match="a result of hmcd_N_M=8/seed_0 filed under hmcd_N_M=8/seed_5"):
        load_experiment(tmp_path / "uav_count")


def test_where_the_command_can_go_on_a_bad_file_is_left_out_with_a_warning(
    files: list[Path], capsys: pytest.CaptureFixture[str]
) -> None:
    files[0].write_bytes(files[0].read_bytes()[:100])
    copy_result(files[4], files[5])  # random seed 1 filed as seed 2
    loaded = load_experiment(files[0].parents[2], strict=False)
    assert [path for path, _ in loaded.files] == [files[1], files[2], files[3], files[4]]
    assert [path for path, _ in loaded.problems] == [files[0], files[5]]
    warned = capsys.readouterr().err
    assert f"warning: {files[0]}: not valid JSON" in warned and f"warning: {files[5]}: duplicate of" in warned
    # the sweep's summary: statistics of the good files, the others listed with their problems
    specs = EXPERIMENTS["convergence"].specs([0, 1, 2], 1000, algos=["hmcd", "random"], eval_episodes=4)
    summary = sweep_results.sweep_summary(files[0].parents[3], "convergence", specs, "convergence-1234abcd", {})
    assert summary["result_files"] == 4 and summary["statistics"]["hmcd"]["seeds"] == [1, 2]
    skipped = [entry["path"] for entry in summary["skipped_result_files"]]  # relative: no machine-local path
    assert skipped == ["hmcd/seed_0/result.json", "random/seed_2/result.json"]
    assert [t["status"] for t in summary["trials"]] == ["missing", *["finished"] * 4, "missing"]


def test_a_damaged_file_at_a_trials_path_does_not_block_the_sweep(
    files: list[Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """The trial counts as not run (it is trained again and its result replaces the file); not "another trial"."""
    files[0].write_bytes(files[0].read_bytes()[:1000])
    specs = EXPERIMENTS["convergence"].specs([0, 1, 2], 1000, algos=["hmcd"], eval_episodes=4)
    todo, others = sweep_results.scan_trials(files[0].parents[3], "convergence", specs)
    assert todo == specs[:1] and others == []
    assert f"warning: {files[0]}: not valid JSON" in capsys.readouterr().err
