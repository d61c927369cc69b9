"""``python -m experiments figure``: the figures on the ``--quick`` smoke setting, run in-process by the sweep's runner.

Each command runs its experiment's trials through :func:`experiments.trial.run_trial` in this process
(:func:`experiments.sweep.run_sweep` with ``workers=0``), writes the sweep's layout
(``<out>/<figure>/<label>/seed_<s>/result.json``, its ``series.json.xz``, ``summary.json``) and draws
``<figure>.png`` from those files with the report's code. The tests check the files, that every number is
finite, and some behaviour: hyperparameters come from the zoo configs, ``ris_size`` builds the env with the
requested element counts, the UAV energy of the Random policy is linear in N_M, ``trajectory`` restores the
scenario of a saved model, every default comes from the one registry.
"""

from __future__ import annotations

import importlib.util
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
import yaml

from experiments import paper, sweep
from experiments.algorithms import LEARNERS, UNTRAINED
from experiments.commands import figure as figure_command
from experiments.result_files import load_experiment
from experiments.sweep_specs import EXPERIMENTS, QUICK_PARAMS, QUICK_SCENARIO, QUICK_TIMESTEPS
from experiments.zoo_config import CONFIG_DIR, zoo_hyperparams
from star_ris_uvaa.episode import Episode

QUICK_EPISODES = QUICK_TIMESTEPS // QUICK_SCENARIO["horizon"]


@pytest.fixture(scope="module", autouse=True)
def _isolated() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MPLBACKEND", "Agg")
        patch.setenv("WANDB_MODE", "offline")
        patch.setattr(sweep, "init_ray", _no_ray)
        threads = th.get_num_threads()
        yield
        th.set_num_threads(threads)


def _no_ray(*args: Any) -> bool:
    raise AssertionError("the in-process runner started Ray")


def run(figure: str, out: Path, *flags: str) -> tuple[dict[str, Any], dict[str, list[dict[str, Any]]]]:
    """Run one subcommand with ``--quick``; check the sweep layout and the figure; return what it returned and
    the result files by label."""
    written = figure_command.main([figure, "--quick", "--out", str(out), *flags])
    folder = out / figure
    summary = json.loads((folder / "summary.json").read_text())
    assert summary == json.loads(json.dumps(written["summary"])) and summary["tune_experiment"] is None
    assert summary["trials"] and all(trial["status"] == "finished" for trial in summary["trials"])
    for trial in summary["trials"]:  # <out>/<figure>/<label>/seed_<s>/result.json with its sidecar
        result = folder / trial["result"]
        assert result == folder / trial["label"] / f"seed_{trial['seed']}" / "result.json"
        assert result.is_file() and (result.parent / "series.json.xz").is_file()
    assert (folder / f"{figure}.png").stat().st_size > 1000 and str(folder / f"{figure}.png") in written["figures"]
    by_label: dict[str, list[dict[str, Any]]] = {}
    for result in load_experiment(folder, figure).results:
        by_label.setdefault(result["label"], []).append(result)
    return written, by_label


def numbers(value: Any) -> Iterator[float]:
    """Every number inside a JSON value."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield float(value)
    elif isinstance(value, dict):
        for item in value.values():
            yield from numbers(item)
    elif isinstance(value, list):
        for item in value:
            yield from numbers(item)


def assert_finite(value: Any) -> None:
    values = list(numbers(value))
    assert values and all(math.isfinite(v) for v in values)


@pytest.fixture(scope="module")
def convergence(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, list[dict[str, Any]]], Path]:
    """One quick ``convergence`` run (2 seeds, models saved), shared by the tests below."""
    out = tmp_path_factory.mktemp("paper")
    return run("convergence", out, "--seeds", "0", "1", "--save-models")[1], out


def test_convergence_writes_one_result_file_per_policy_and_seed(
    convergence: tuple[dict[str, list[dict[str, Any]]], Path],
) -> None:
    results, out = convergence
    assert set(results) == set(EXPERIMENTS["convergence"].algos)  # the registry's policies
    for label, items in results.items():
        assert sorted(r["spec"]["seed"] for r in items) == [0, 1]
        for result in items:
            assert [row["seed"] for row in result["episodes"]] == [100_000, 100_001]
            assert_finite(result["summary"])
            if label in UNTRAINED:
                assert result["spec"]["timesteps"] == 0 and result["history"] == []
                continue
            assert result["spec"]["timesteps"] == QUICK_TIMESTEPS and result["train_seconds"] > 0
            assert len(result["history"]) == QUICK_EPISODES
            assert result["history"][-1]["timesteps"] == QUICK_TIMESTEPS
            assert (out / "convergence" / label / f"seed_{result['spec']['seed']}" / "model.zip").is_file()
            assert_finite(result["history"])


def test_the_figure_is_drawn_from_the_result_files(
    convergence: tuple[dict[str, list[dict[str, Any]]], Path],
) -> None:
    _, out = convergence
    folder = out / "convergence"
    figure = folder / "convergence.png"
    figure.unlink()
    drawn = paper.draw_figure("convergence", folder)  # from the files alone, nothing trained
    assert figure.stat().st_size > 1000 and str(figure) in drawn["figures"]
    assert str(folder / "convergence_trajectories.png") in drawn["figures"]  # the convergence kind's top views
    for algo in LEARNERS:
        assert f"| {algo} | - | 2 | 100 |" in drawn["table"]


def test_convergence_uses_the_zoo_configs(convergence: tuple[dict[str, list[dict[str, Any]]], Path]) -> None:
    results, _ = convergence
    for algo in LEARNERS:
        config = yaml.safe_load((CONFIG_DIR / f"{algo}.yml").read_text())["StarRisUvaa-v0"]
        expected = {key: value for key, value in {**config, **QUICK_PARAMS}.items() if key != "n_timesteps"}
        for result in results[algo]:  # --quick overrides learning_starts, batch_size and buffer_size only
            assert result["hyperparams"] == json.loads(json.dumps(expected, default=str))


@pytest.mark.parametrize(
    ("figure", "key", "values"), [("lr", "learning_rate", [7e-4, 1e-4]), ("gamma", "gamma", [0.9, 0.999])]
)
def test_hyperparameter_sweeps(figure: str, key: str, values: list[float], tmp_path: Path) -> None:
    _, results = run(figure, tmp_path, "--algos", "hmcd", "--values", *map(str, values))
    labels = [f"hmcd_{EXPERIMENTS[figure].symbol}={value:g}" for value in values]
    assert sorted(results) == sorted(labels)
    for label, value in zip(labels, values):
        (result,) = results[label]
        assert result["spec"]["hyperparams"][key] == value and result["hyperparams"][key] == value
        assert len(result["history"]) == QUICK_EPISODES
        assert_finite(result["history"])


def test_uav_count_sweeps_every_policy(tmp_path: Path) -> None:
    written, results = run("uav_count", tmp_path)
    policies = EXPERIMENTS["uav_count"].algos
    assert set(results) == {f"{algo}_N_M={value:g}" for algo in policies for value in (2, 3)}
    for label, (result,) in results.items():
        assert result["scenario"]["n_uavs"] == int(label.rsplit("=", 1)[1])  # read back as resolved
        assert_finite(result["summary"])
    for algo in policies:
        assert f"| {algo}_N_M=2 | 2 | 1 |" in written["table"] and f"| {algo}_N_M=3 | 3 | 1 |" in written["table"]


def test_uav_count_energy_is_linear_in_the_swarm_size(tmp_path: Path) -> None:
    """Total energy per episode of the Random policy ~ N_M x the per-UAV energy.

    The slot energy of eq. 15 depends only on the UAV's own motion, so under uniform random actions
    the per-UAV episode energy does not depend on N_M. The per-UAV mean over N_M x 40 UAV-episodes has a
    relative std of about 0.125 / sqrt(40 N_M) (a coefficient of variation of about 12.5% per UAV-episode),
    so E(4) / (2 E(2)) has a relative std of about 1.7%; 8% is over 4 sigma, while energy counted for one UAV
    (ratio 0.5) or growing as N_M^2 (ratio 2) is far outside. The run is seeded, hence reproducible.
    """
    _, results = run("uav_count", tmp_path, "--algos", "random", "--values", "2", "4", "--eval-episodes", "40")
    (small,), (large,) = results["random_N_M=2"], results["random_N_M=4"]
    assert len(small["episodes"]) == 40
    energy = [small["summary"]["energy_kj"], large["summary"]["energy_kj"]]
    assert energy[1] / (2.0 * energy[0]) == pytest.approx(1.0, rel=0.08)
    per_uav_slot_kj = energy[0] / (2 * QUICK_SCENARIO["horizon"])
    assert 0.126 < per_uav_slot_kj < 0.170  # 126-170 J per UAV and slot on average (docs/training.md)


def test_ris_size_builds_the_requested_element_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, results = run("ris_size", tmp_path, "--algos", "hmcd", "random", "--values", "6", "12")
    printed = capsys.readouterr().out
    assert "hmcd_N_S=12" in printed and str(tmp_path / "ris_size" / "summary.json") in printed
    assert set(results) == {"hmcd_N_S=6", "hmcd_N_S=12", "random_N_S=6", "random_N_S=12"}
    for label, (result,) in results.items():  # the scenario each trial resolved and recorded
        value = int(label.rsplit("=", 1)[1])
        assert result["scenario"]["ris_rows"] * result["scenario"]["ris_cols"] == value
        assert (result["scenario"]["ris_rows"], result["scenario"]["ris_cols"]) == (value // 3, 3)
        assert_finite(result["summary"])
    with pytest.raises(SystemExit, match="not a multiple of ris_cols"):
        figure_command.main(["ris_size", "--quick", "--out", str(tmp_path), "--values", "7"])


def test_trajectory_of_a_saved_model_restores_its_scenario(
    convergence: tuple[dict[str, list[dict[str, Any]]], Path], tmp_path: Path
) -> None:
    _, out = convergence
    model = out / "convergence" / "hmcd" / "seed_0" / "model.zip"  # --save-models: beside its result file
    assert model.is_file()
    # no scenario overrides: the quick scenario comes from the trial's result file beside the model
    results = figure_command.main(["trajectory", "--model", str(model), "--out", str(tmp_path), "--eval-episodes", "1"])
    assert results["env_kwargs"] == QUICK_SCENARIO
    horizon, n_uavs = QUICK_SCENARIO["horizon"], QUICK_SCENARIO["n_uavs"]
    uavs = results["uav_positions"]
    assert (len(uavs), len(uavs[0]), len(uavs[0][0])) == (horizon + 1, n_uavs, 3)
    assert len(results["user_positions"]) == horizon + 1 and len(results["mean_distance_to_ris_m"]) == horizon + 1
    box = results["flight_box"]
    assert all(box["z"][0] - 1e-6 <= uav[2] <= box["z"][1] + 1e-6 for slot in uavs for uav in slot)
    assert_finite(results["episode"])
    assert (tmp_path / "trajectory" / "trajectory.png").stat().st_size > 1000
    html = Path(results["html"])
    assert html == tmp_path / "trajectory" / "trajectory.html" and "Plotly.newPlot" in html.read_text()
    episode = Episode.load(results["episode_file"])  # the viewer's data: the same episode
    np.testing.assert_allclose(episode.uav_positions, uavs)
    assert episode.metadata["seed"] == results["eval_seed"]


def test_trajectory_trains_briefly_without_a_model(tmp_path: Path) -> None:
    written = figure_command.main(["trajectory", "--quick", "--out", str(tmp_path)])
    trial = tmp_path / "trajectory" / "hmcd" / "seed_0"
    assert Path(written["model"]) == trial / "model.zip" and Path(written["model"]).is_file()
    result = json.loads((trial / "result.json").read_text())
    assert result["train_seconds"] > 0 and (trial / "series.json.xz").is_file()
    assert written["summary"]["trials"][0]["status"] == "finished"
    assert (tmp_path / "trajectory" / "trajectory.png").stat().st_size > 1000
    assert_finite(written["uav_positions"])


def test_a_finished_trial_is_not_run_again(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flags = ["--algos", "random", "hover", "--values", "2"]
    run("uav_count", tmp_path, *flags)
    files = sorted((tmp_path / "uav_count").glob("*/seed_0/*"))
    before = {path: path.read_bytes() for path in files}
    capsys.readouterr()
    run("uav_count", tmp_path, *flags)
    assert "running" not in capsys.readouterr().out
    assert {path: path.read_bytes() for path in files} == before


def test_paper_budget_and_overrides_resolve(tmp_path: Path) -> None:
    parser = figure_command.build_parser()
    specs = figure_command.trial_specs(parser.parse_args(["uav_count", "--paper-budget", "direct_blockage_db=10"]))
    assert {spec.timesteps for spec in specs if spec.trained} == {300_000}
    assert {spec.timesteps for spec in specs if not spec.trained} == {0}
    assert all(spec.env_kwargs["direct_blockage_db"] == 10 for spec in specs)
    assert sorted({spec.env_kwargs["n_uavs"] for spec in specs}) == [4, 8, 12, 16]
    assert sorted({spec.seed for spec in specs}) == list(EXPERIMENTS["uav_count"].seeds)
    assert all(spec.hyperparams == {} for spec in specs if spec.algo == "random")
    specs = figure_command.trial_specs(parser.parse_args(["convergence", "--timesteps", "7", "--param", "tau=0.01"]))
    (sal, *_) = [spec for spec in specs if spec.algo == "sal"]
    assert sal.timesteps == 7 and sal.hyperparams["tau"] == 0.01
    with pytest.raises(SystemExit):
        parser.parse_args(["convergence", "--timesteps", "7", "--paper-budget"])


def _configurations(experiment: Any) -> list[tuple[Any, ...]]:
    return experiment.configurations(list(experiment.values), list(experiment.algos), {})


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_every_default_comes_from_the_one_registry(name: str) -> None:
    """No second registry of the figures: the subcommands are the experiments, their defaults the registry's."""
    assert importlib.util.find_spec("experiments.figures") is None
    experiment = EXPERIMENTS[name]
    parser = figure_command.build_parser()
    for quick in (False, True):
        specs = figure_command.trial_specs(parser.parse_args([name, *(["--quick"] if quick else [])]))
        seeds = experiment.seeds[:1] if quick else experiment.seeds
        wanted = experiment.specs(
            seeds,
            QUICK_TIMESTEPS if quick else experiment.timesteps,
            values=experiment.quick_values if quick else None,
            env_kwargs=QUICK_SCENARIO if quick else {},
            params=QUICK_PARAMS if quick else {},
            eval_episodes=paper.QUICK_EVAL_EPISODES if quick else paper.EVAL_EPISODES,
        )
        assert specs == wanted and {spec.algo for spec in specs} <= {row[1] for row in _configurations(experiment)}
        swept = sorted({v for spec in specs if (v := experiment.value_of(spec)) is not None})
        values = experiment.quick_values if quick else experiment.values
        assert swept == sorted(float(v) for v in values) if experiment.key else swept == []


def test_zoo_hyperparams_convert_like_rl_zoo3(tmp_path: Path) -> None:
    policy, kwargs, raw = zoo_hyperparams("hmcd")
    assert policy == "MlpPolicy" and not {"n_timesteps", "callback", "policy"} & kwargs.keys()
    assert kwargs["learning_rate"](1.0) == pytest.approx(7e-4)  # rl_zoo3's ConstantSchedule
    assert raw["n_timesteps"] == 300_000
    (tmp_path / "masac.yml").write_text(
        "StarRisUvaa-v0:\n  n_timesteps: 10\n  policy: MlpPolicy\n  train_freq: [2, step]\n"
        '  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"\n'
    )
    _, kwargs, _ = zoo_hyperparams("masac", {"gamma": 0.5}, config_dir=tmp_path)
    assert kwargs["policy_kwargs"] == {"net_arch": [64, 64], "activation_fn": th.nn.Tanh}
    assert kwargs["train_freq"] == (2, "step") and kwargs["gamma"] == 0.5
    (tmp_path / "sal.yml").write_text("StarRisUvaa-v0:\n  n_timesteps: 10\n  normalize: true\n")
    with pytest.raises(ValueError, match="normalize"):
        zoo_hyperparams("sal", config_dir=tmp_path)
