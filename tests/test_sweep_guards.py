"""What the sweep refuses before Ray starts (bad ``--param``, unwritable folders, Tune storage it did not
write), its exit status, and which Tune experiment it restores. No trial trains here: each refusal comes in about
a second, before ``ray.init``."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import pytest

from experiments import sweep, sweep_storage
from experiments.commands import sweep as sweep_command
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO

QUICK = ["convergence", "--quick", "--algos", "hmcd", "--seeds", "0"]


@pytest.fixture(autouse=True)
def _no_ray(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Ray must not start in these tests; the signing key is the test's own."""

    def refuse(*args: Any, **kwargs: Any) -> bool:
        raise AssertionError("Ray was started")

    monkeypatch.setattr(sweep, "init_ray", refuse)
    monkeypatch.setenv(sweep_storage.KEY_VARIABLE, str(tmp_path / "key"))


def run(tmp_path: Path, *extra: str) -> Any:
    return sweep_command.main(
        [*QUICK, "--results", str(tmp_path / "results"), "--storage", str(tmp_path / "tune"), *extra]
    )


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--param", "nonsense_key=1"], r"hmcd \(hmcd, --param .*nonsense_key=1\): TypeError: .*'nonsense_key'"),
        (["--param", "batch_size=-5"], r"hmcd \(hmcd, --param .*batch_size=-5.*\): ValueError: `batch_size` must be"),
        (["--param", "gamma=1.5"], "`gamma` must lie in \\[0, 1\\], got 1.5"),
        (["--param", "warmup_policy='nope'"], "warmup_policy must name a scripted policy"),
        (["--workers", "-1"], "--workers must be >= 0, got -1"),
        (["--max-failures", "-1"], "--max-failures must be >= 0, got -1"),
        (["--checkpoint-every", "30"], "--checkpoint-every 30 is not a multiple >= 0 of the horizon 20"),
    ],
)
def test_bad_settings_stop_the_sweep_before_ray_starts(tmp_path: Path, flags: list[str], message: str) -> None:
    with pytest.raises(SystemExit, match=f"(?s)the sweep did not start:.*{message}"):
        run(tmp_path, *flags)
    assert not (tmp_path / "tune").exists() or not any((tmp_path / "tune").iterdir())


def test_an_unwritable_results_folder_stops_the_sweep_before_training(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(SystemExit, match=f"--results {blocker}/convergence is not writable"):
        sweep_command.main([*QUICK, "--results", str(blocker), "--storage", str(tmp_path / "tune")])
    with pytest.raises(SystemExit, match=f"--storage {blocker}/tune is not writable"):
        sweep_command.main([*QUICK, "--results", str(tmp_path / "results"), "--storage", str(blocker / "tune")])


def test_the_command_exits_non_zero_when_a_trial_did_not_finish(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    statuses = {"hmcd_seed0": "failed", "hmcd_seed1": "finished", "hmcd_seed2": "missing"}

    def fake(*args: Any, **kwargs: Any) -> dict[str, Any]:
        return {"trials": [{"run_name": name, "status": status} for name, status in statuses.items()]}

    monkeypatch.setattr(sweep, "run_sweep", fake)
    with pytest.raises(SystemExit, match=r"^2 of 3 trials did not finish: \['hmcd_seed0', 'hmcd_seed2'\]$"):
        run(tmp_path)
    statuses["hmcd_seed0"] = statuses["hmcd_seed2"] = "finished"
    assert run(tmp_path)["trials"][0]["status"] == "finished"


class Planted:
    """A pickle that, when loaded, writes a marker file (what a stranger's ``tuner.pkl`` could do)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.write_text, (self.marker, "code ran"))


def experiment_path(tmp_path: Path) -> Path:
    specs = EXPERIMENTS["convergence"].specs(
        [0], 100, algos=["hmcd"], env_kwargs=QUICK_SCENARIO, params=QUICK_PARAMS, eval_episodes=10
    )
    return tmp_path / "tune" / f"convergence-{sweep.fingerprint(specs)}"


def test_a_planted_tuner_pkl_is_never_unpickled(tmp_path: Path) -> None:
    folder = experiment_path(tmp_path)
    folder.mkdir(parents=True)
    marker = tmp_path / "marker"
    (folder / "tuner.pkl").write_bytes(pickle.dumps(Planted(marker)))
    assert not marker.exists()
    with pytest.raises(SystemExit, match=f"{folder}/tuner.pkl: no sweep_owner.json beside it.*--trust-storage"):
        run(tmp_path)
    # a record copied from one of your own sweeps does not sign another tuner.pkl
    (folder / "sweep_owner.json").write_text(json.dumps({"hmac_sha256": "0" * 64, "user": "someone"}))
    with pytest.raises(SystemExit, match=r"was not signed with your key .* or the file changed since"):
        run(tmp_path)
    assert not marker.exists()


def test_a_signed_tune_experiment_is_accepted_and_a_changed_one_refused(tmp_path: Path) -> None:
    folder = tmp_path / "tune" / "exp"
    folder.mkdir(parents=True)
    (folder / "tuner.pkl").write_bytes(pickle.dumps({"tuner": "state"}))
    sweep_storage.sign_owner(str(folder))
    sweep_storage.check_owner(str(folder))  # passes: written and signed by this user
    record = json.loads((folder / "sweep_owner.json").read_text())
    assert record["signed"] == "tuner.pkl" and len(record["hmac_sha256"]) == 64
    assert oct((tmp_path / "key").stat().st_mode & 0o777) == "0o600"
    (folder / "tuner.pkl").write_bytes(pickle.dumps({"tuner": "changed"}))
    with pytest.raises(SystemExit, match="or the file changed since"):
        sweep_storage.check_owner(str(folder))
    sweep_storage.check_owner(str(folder), trust=True)  # the documented way round, with a warning
    (tmp_path / "key").write_bytes(b"another user's key" * 2)
    (folder / "tuner.pkl").write_bytes(pickle.dumps({"tuner": "state"}))
    with pytest.raises(SystemExit, match="was not signed with your key"):
        sweep_storage.check_owner(str(folder))


def test_a_changed_default_names_a_new_tune_experiment(monkeypatch: pytest.MonkeyPatch) -> None:
    """The Tune experiment of a command is named after its trials as they resolve: the same command finds its
    own again, but once a zoo default (here HMCD's ``train_freq``) or a scenario default has changed it starts a
    new one instead of restoring trials that are no longer the command's."""
    specs = EXPERIMENTS["convergence"].specs([0, 1], 100, algos=["hmcd"], env_kwargs=QUICK_SCENARIO)
    before = sweep.fingerprint(specs)
    assert sweep.fingerprint(list(specs)) == before
    resolve_learner, resolve_scenario = sweep.resolved_hyperparams, sweep.resolved_scenario
    monkeypatch.setattr(sweep, "resolved_hyperparams", lambda spec: {**resolve_learner(spec), "train_freq": 1})
    assert sweep.fingerprint(specs) != before
    monkeypatch.setattr(sweep, "resolved_hyperparams", resolve_learner)
    monkeypatch.setattr(sweep, "resolved_scenario", lambda env: {**resolve_scenario(env), "separation_constraint": "x"})
    assert sweep.fingerprint(specs) != before


def test_a_restored_trial_with_a_result_of_an_older_format_is_warned_about_not_copied(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A Tune experiment restored after the result format changed hands back trials whose checkpoints hold
    files of the older format; the sweep leaves the results tree as it is and says so instead of failing
    after the training."""
    from types import SimpleNamespace

    from ray import tune
    from result_fixtures import edit, write_experiment

    from experiments import sweep_ray

    def truth(algo: str, value: float | None) -> dict[str, float]:
        return {"episode_reward": 300.0, "rate_mbps": 4.0, "energy_kj": 120.0}

    (made,) = write_experiment(tmp_path / "old", "convergence", truth, seeds=(0,), algos=["hmcd"])
    edit(made, lambda result: result["scenario"].pop("residual_base"))  # a field the format gained since
    outcome = SimpleNamespace(checkpoint=tune.Checkpoint.from_directory(str(made.parent)), error=None, config={})
    tuner = SimpleNamespace(fit=lambda: [outcome])
    results = tmp_path / "results"
    assert sweep_ray._fit(tuner, None, results, "convergence", [], str(tmp_path / "tune" / "none")) == []
    assert not results.exists()
    warning = capsys.readouterr().err
    assert f"{made}: scenario has no residual_base" in warning and warning.rstrip().endswith("; not copied")
