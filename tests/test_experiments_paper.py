"""``python -m experiments.paper``: every figure's subcommand on the ``--quick`` smoke setting.

Each command writes ``<out>/<figure>/results.json`` and ``<figure>.png``; the tests check the JSON's
keys and shapes, that every number is finite, and some behaviour: hyperparameters come from the zoo
configs, ``ris_size`` builds the env with the requested element counts, the UAV energy of the Random
policy is linear in N_M, ``trajectory`` restores the scenario of a saved model.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
import yaml

from experiments import paper
from experiments.zoo_config import CONFIG_DIR, zoo_hyperparams
from star_ris_uvaa.episode import Episode

LABELS = ["HMCD", "MASAC", "MADDPG", "SAL"]
QUICK_EPISODES = paper.QUICK_TIMESTEPS // paper.QUICK_SCENARIO["horizon"]


@pytest.fixture(scope="module", autouse=True)
def _isolated() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MPLBACKEND", "Agg")
        patch.setenv("WANDB_MODE", "offline")
        threads = th.get_num_threads()
        yield
        th.set_num_threads(threads)


def run(figure: str, out: Path, *flags: str) -> dict[str, Any]:
    """Run one subcommand with ``--quick``; check the files; return the JSON as written."""
    paper.main([figure, "--quick", "--out", str(out), *flags])
    folder = out / figure
    assert (folder / f"{figure}.png").stat().st_size > 1000
    results = json.loads((folder / "results.json").read_text())
    assert results["figure"] == figure and results["wall_seconds"] > 0
    assert results["settings"]["quick"] and results["png"] == str(folder / f"{figure}.png")
    return results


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
def convergence(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    """One quick ``convergence`` run (2 seeds, models saved), shared by the tests below."""
    out = tmp_path_factory.mktemp("paper")
    return run("convergence", out, "--seeds", "0", "1", "--save-models"), out


def test_convergence_curves_have_one_row_per_seed(convergence: tuple[dict[str, Any], Path]) -> None:
    results, _ = convergence
    assert list(results["curves"]) == LABELS
    for curve in results["curves"].values():
        assert curve["episodes"] == list(range(1, QUICK_EPISODES + 1))
        assert [len(row) for row in curve["reward_per_seed"]] == [QUICK_EPISODES] * 2
        for key in ("reward_mean", "reward_std", "rate_mbps_mean", "energy_kj_mean", "timesteps"):
            assert len(curve[key]) == QUICK_EPISODES
        assert curve["timesteps"][-1] == paper.QUICK_TIMESTEPS
        assert min(curve["reward_std"]) >= 0
        # the band drawn is a 95% bootstrap CI over the two seeds (experiments.stats), around the mean
        assert all(lo <= m <= hi for lo, m, hi in zip(curve["reward_low"], curve["reward_mean"], curve["reward_high"]))
        assert_finite(curve)
    assert list(results["evaluation"]) == [*LABELS, "Random"]
    assert_finite(results["evaluation"])
    assert results["eval_seeds"] == [100_000, 100_001]
    assert all(len(seconds) == 2 for seconds in results["train_seconds"].values())
    assert results["settings"]["timesteps_per_algo"] == dict.fromkeys(["hmcd", "masac", "maddpg", "sal"], 100)


def test_convergence_uses_the_zoo_configs(convergence: tuple[dict[str, Any], Path]) -> None:
    results, _ = convergence
    for algo, label in zip(["hmcd", "masac", "maddpg", "sal"], LABELS):
        config = yaml.safe_load((CONFIG_DIR / f"{algo}.yml").read_text())["StarRisUvaa-v0"]
        expected = {**config, **paper.QUICK_PARAMS}  # --quick overrides learning_starts and batch_size only
        assert results["hyperparams"][label] == expected


@pytest.mark.parametrize(
    ("figure", "key", "values"), [("lr", "learning_rate", [7e-4, 1e-4]), ("gamma", "gamma", [0.9, 0.999])]
)
def test_hyperparameter_sweeps(figure: str, key: str, values: list[float], tmp_path: Path) -> None:
    results = run(figure, tmp_path, "--values", *map(str, values))
    assert len(results["curves"]) == len(values)
    for (label, curve), value in zip(results["curves"].items(), values):
        assert label.endswith(f"={value:g}")
        assert results["hyperparams"][label][key] == value
        assert len(curve["reward_mean"]) == QUICK_EPISODES
        assert_finite(curve)


def test_uav_count_sweeps_all_five_algorithms(tmp_path: Path) -> None:
    results = run("uav_count", tmp_path)
    assert results["x"] == [2.0, 3.0]
    assert list(results["series"]) == [*LABELS, "Random"]
    for series in results["series"].values():
        assert set(series) == {"rate_mbps", "energy_kj"}
        assert all(len(series[key][stat]) == 2 for key in series for stat in ("mean", "std", "low", "high"))
        # one seed: the CI over seeds (the error bars) collapses to the mean
        assert series["rate_mbps"]["low"] == pytest.approx(series["rate_mbps"]["mean"])
    assert [point["env_n_uavs"] for point in results["points"]] == [2] * 5 + [3] * 5
    assert_finite(results["series"])


def test_uav_count_energy_is_linear_in_the_swarm_size(tmp_path: Path) -> None:
    """Total energy per episode of the Random policy ~ N_M x the per-UAV energy.

    The slot energy of eq. 15 depends only on the UAV's own motion, so under uniform random actions
    the per-UAV episode energy does not depend on N_M. Measured on this scenario (300 episodes of 10
    slots): mean 1565 J, std 195 J, a coefficient of variation of 12.5% per UAV-episode. The per-UAV
    mean over N_M x 40 UAV-episodes has a relative std of 0.125 / sqrt(40 N_M), so E(4) / (2 E(2))
    has a relative std of about 1.7%; 8% is over 4 sigma, while energy counted for one UAV (ratio
    0.5) or growing as N_M^2 (ratio 2) is far outside. The run is seeded, hence reproducible.
    """
    results = run("uav_count", tmp_path, "--algos", "random", "--values", "2", "4", "--eval-episodes", "40")
    energy = results["series"]["Random"]["energy_kj"]["mean"]
    assert energy[1] / (2.0 * energy[0]) == pytest.approx(1.0, rel=0.08)
    per_uav_slot_kj = energy[0] / (2 * paper.QUICK_SCENARIO["horizon"])
    assert 0.126 < per_uav_slot_kj < 0.170  # 126-170 J per UAV and slot on average (docs/training.md)


def test_ris_size_builds_the_requested_element_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    results = run("ris_size", tmp_path, "--algos", "hmcd", "random", "--values", "6", "12")
    printed = capsys.readouterr().out
    assert "N_S = 12" in printed and str(tmp_path / "ris_size" / "results.json") in printed
    assert results["x"] == [6.0, 12.0] and list(results["series"]) == ["HMCD", "Random"]
    for point in results["points"]:  # read back from the env each model was built on
        assert point["env_ris_elements"] == point["value"]
        assert (point["env_ris_rows"], point["env_ris_cols"]) == (point["value"] // 3, 3)
    assert_finite(results["series"])
    with pytest.raises(SystemExit, match="multiples of ris_cols"):
        paper.main(["ris_size", "--quick", "--out", str(tmp_path), "--values", "7"])


def test_trajectory_of_a_saved_model_restores_its_scenario(
    convergence: tuple[dict[str, Any], Path], tmp_path: Path
) -> None:
    _, out = convergence
    model = out / "convergence" / "models" / "hmcd_seed0.zip"
    assert model.is_file()
    # no scenario overrides: the 3-UAV scenario comes from the model's saved env kwargs
    results = paper.main(["trajectory", "--model", str(model), "--out", str(tmp_path), "--eval-episodes", "1"])
    assert results["env_kwargs"] == paper.QUICK_SCENARIO
    horizon, n_uavs = paper.QUICK_SCENARIO["horizon"], paper.QUICK_SCENARIO["n_uavs"]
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
    results = run("trajectory", tmp_path)
    assert Path(results["model"]).is_file() and results["train_seconds"] > 0
    assert_finite(results["uav_positions"])


def test_paper_budget_and_overrides_resolve(tmp_path: Path) -> None:
    parser = paper.build_parser()
    settings = paper.settings_from_args(parser.parse_args(["uav_count", "--paper-budget", "direct_blockage_db=10"]), [])
    assert settings.timesteps is None and settings.budget("hmcd") == 300_000
    assert settings.env_kwargs == {"direct_blockage_db": 10} and settings.values == [4, 8, 12, 16]
    assert settings.seeds == list(paper.FIGURES["uav_count"].seeds) and settings.overrides("random") == {}
    arguments = parser.parse_args(["convergence", "--timesteps", "7", "--param", "tau=0.01"])
    settings = paper.settings_from_args(arguments, [])
    assert settings.budget("sal") == 7 and settings.overrides("sal") == {"tau": 0.01}
    with pytest.raises(SystemExit):
        parser.parse_args(["convergence", "--timesteps", "7", "--paper-budget"])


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
