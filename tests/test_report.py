"""docs/results.md and its figures rebuilt from fixture result files (experiments.report, experiments.claims).

The fixtures (tests/result_fixtures.py) are synthetic result files in the sweep's layout (5 seeds, evaluation
curves flat over the second half of each run, every learner above the scripted ``toward_ris``) whose true
means are chosen so that each verdict occurs: the paper's convergence ranking and reward gains hold
exactly, the default-scenario N_M trends hold, the weak-direct-path N_M data contradict the rate claims,
HMCD's energy there equals MASAC's (inconclusive), Random's N_S gain is 20 % instead of the claimed 66.7 %
(contradicted), ``convergence_penalty`` has no scripted reference (its learners cannot pass the gate), and
several experiments are absent ("not run").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from result_fixtures import edit, write_experiment

from experiments import claims, report, stats, verdicts
from experiments.commands import figure as figure_command
from experiments.result_files import read_result
from experiments.trial import resolved_scenario

REWARDS = {
    "hmcd": 225.0,
    "masac": 100.0,
    "maddpg": 75.0,
    "sal": 50.0,
    "random": 20.0,
    "hover": 30.0,
    "toward_ris": 40.0,
    "best_scripted": 45.0,
}
BASE_RATE = {
    "hmcd": 3.0,
    "masac": 2.8,
    "maddpg": 2.6,
    "sal": 2.4,
    "random": 2.0,
    "hover": 2.2,
    "toward_ris": 4.0,
    "best_scripted": 4.2,
}
ENERGY = {
    "hmcd": 10.0,
    "masac": 11.0,
    "maddpg": 12.0,
    "sal": 13.0,
    "random": 14.0,
    "hover": 9.0,
    "toward_ris": 9.5,
    "best_scripted": 9.6,
}
ENERGY_CLAIM = "Total UAV energy grows with N_M (any policy: judged from the scripted references)"
RIS_GAINS = {**claims.RIS_GAINS, "random": 0.20, "hover": 0.10, "toward_ris": 0.15, "best_scripted": 0.12}


def convergence(algo: str, value: float | None) -> dict[str, float]:
    return {"episode_reward": REWARDS[algo], "rate_mbps": BASE_RATE[algo], "energy_kj": ENERGY[algo]}


def uav_count(algo: str, value: float | None) -> dict[str, float]:
    assert value is not None
    return {
        "episode_reward": REWARDS[algo],
        "rate_mbps": BASE_RATE[algo] * (1 + 0.1 * value),
        "energy_kj": ENERGY[algo] * value,
    }


def uav_count_blocked(algo: str, value: float | None) -> dict[str, float]:
    """Rates fall with N_M and HMCD's is the lowest; energy grows, HMCD's exactly MASAC's (noise-free)."""
    assert value is not None
    rate = (5.0 - BASE_RATE[algo]) * (1 - 0.02 * value)
    energy = (ENERGY["masac"] if algo == "hmcd" else ENERGY[algo]) * value
    return {"episode_reward": REWARDS[algo], "rate_mbps": rate, "energy_kj": energy}


def ris_size(algo: str, value: float | None) -> dict[str, float]:
    assert value is not None
    rate = BASE_RATE[algo] * (1 + RIS_GAINS[algo] * (value - 60) / 40)
    return {"episode_reward": REWARDS[algo], "rate_mbps": rate, "energy_kj": ENERGY[algo]}


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    """The report of the fixture result files (written once for the module)."""
    root = tmp_path_factory.mktemp("report")
    results, docs = root / "results", root / "docs"
    # exact rewards and N_S rates, so that the claimed percentages are met exactly; noisy N_M data
    write_experiment(results, "convergence", convergence, noise={"rate_mbps": 0.02, "energy_kj": 0.02})
    write_experiment(results, "uav_count", uav_count)
    write_experiment(results, "uav_count_blocked", uav_count_blocked, noise={"rate_mbps": 0.02})
    write_experiment(results, "ris_size", ris_size, noise=0.0)
    write_experiment(results, "ablation", convergence, algos=["hmcd", "hmcd_no_attention", "hover", "random"])
    write_experiment(results, "convergence_penalty", convergence, algos=["hmcd", "random"])
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MPLBACKEND", "Agg")
        patch.setattr(stats, "REPS", 200)
        written = figure_command.main(["report", "--results", str(results), "--docs", str(docs)])
    return written, docs


def verdicts_of(written: dict[str, Any]) -> dict[tuple[str, str], str]:
    return {(row["claim"], row["scenario"]): row["verdict"] for row in written["claims"]}


def test_claims_get_the_verdicts_their_data_imply(rebuilt: tuple[dict[str, Any], Path]) -> None:
    found = verdicts_of(rebuilt[0])
    default, blocked = "default", "direct_blockage_db=10"
    penalties = "area_constraint=penalty, separation_constraint=penalty"
    expected = {
        ("Convergence ranking (final reward): HMCD > MASAC > MADDPG > SAL > Random", default): verdicts.REPRODUCED,
        ("HMCD converges fastest (area under the training curve)", default): verdicts.REPRODUCED,
        ("HMCD reward +125% vs MASAC", default): verdicts.REPRODUCED,
        ("HMCD reward +200% vs MADDPG", default): verdicts.REPRODUCED,
        ("Sum rate grows with N_M (every algorithm)", default): verdicts.REPRODUCED,
        (ENERGY_CLAIM, default): verdicts.REPRODUCED,
        ("HMCD has the highest sum rate at every N_M", default): verdicts.REPRODUCED,
        ("HMCD has the lowest energy at every N_M", default): verdicts.REPRODUCED,
        ("Sum rate grows with N_M (every algorithm)", blocked): verdicts.CONTRADICTED,
        (ENERGY_CLAIM, blocked): verdicts.REPRODUCED,
        ("HMCD has the highest sum rate at every N_M", blocked): verdicts.CONTRADICTED,
        ("HMCD has the lowest energy at every N_M", blocked): verdicts.INCONCLUSIVE,
        ("HMCD sum rate +39.3% from 60 to 100 STAR-RIS elements", default): verdicts.REPRODUCED,
        ("SAL sum rate +30.0% from 60 to 100 STAR-RIS elements", default): verdicts.REPRODUCED,
        ("Random sum rate +66.7% from 60 to 100 STAR-RIS elements", default): verdicts.CONTRADICTED,
        ("MADDPG sum rate +34.7% from 60 to 100 STAR-RIS elements", blocked): verdicts.NOT_RUN,
        ("HMCD reward +125% vs MASAC", penalties): verdicts.NOT_RUN,
        ("HMCD reward +125% vs MASAC", "separation_constraint=penalty"): verdicts.NOT_RUN,  # no result files
        # no scripted reference was run beside HMCD: it cannot pass the gate
        ("Convergence ranking (final reward): HMCD > MASAC > MADDPG > SAL > Random", penalties): verdicts.NOT_CONVERGED,
    }
    assert {key: found.get(key) for key in expected} == expected
    # five convergence experiments (convergence_paper and convergence_exact among them), Fig. 2(a) and 2(b), N_M,
    # N_S, the ablation
    assert len(found) == 5 * 4 + 3 + 2 + 2 * 4 + 2 * 5 + 5


def test_results_md_lists_claims_tables_and_figures(rebuilt: tuple[dict[str, Any], Path]) -> None:
    written, docs = rebuilt
    text = (docs / "results.md").read_text()
    assert (
        "| claim (paper) | scenario | measured: value [bootstrap 95% CI], t [t-interval], p | budget | "
        "convergence gate | verdict |"
    ) in text
    budget = "5 seeds x 1,000 slots, 4 eval. episodes (paper: 3,000 episodes); tuning seeds"
    assert f"{budget} | 4 of 4 pass | **reproduced** |" in text
    assert "measured order HMCD > MASAC > MADDPG > SAL > Random" in text
    assert "HMCD reward +125% vs MASAC | default | +125.0% [+125.0, +125.0]" in text
    assert "N_S 60 -> 100: +39.3% [+39.3, +39.3]" in text and "N_M 4 -> 16: HMCD +" in text
    assert "N_M 4: MASAC - HMCD 0.00 [0.00, 0.00]" in text  # lower is better: the rival's excess
    assert "5 seeds, untrained, 4 eval. episodes" in text
    for absent in ("lr", "gamma", "ris_size_blocked"):
        assert f"not run (no result files under `{docs.parent / 'results'}/{absent}/`)" in text
    assert "| hmcd_N_M=16 | 16 | 5 | 1,000 |" in text and "0123456789abcdef" in text
    assert "| no scripted reference run |" in text  # convergence_penalty's HMCD: no reference beside it
    names = (
        "convergence",
        "convergence_profiles",
        "convergence_trajectories",
        "convergence_approach",
        "uav_count",
        "ris_size",
        "ablation",
    )
    for name in (*names, "uav_count_blocked"):
        assert (docs / "figures" / f"{name}.png").stat().st_size > 5000
        assert f"(figures/{name}.png)" in text
    assert [Path(p).name for p in written["figures"]["convergence"]][-1] == "convergence_approach.png"
    assert set(written["figures"]) == {
        "convergence",
        "convergence_penalty",
        "uav_count",
        "uav_count_blocked",
        "ris_size",
        "ablation",
    }
    assert "measured order HMCD > Random" in text and "not run: MASAC, MADDPG, SAL" in text
    # the fixture's two UAVs fly from (1500 | 1510, 1400, 75) to (1500 | 1510, 1449, 61), 5.1 m per slot, and end
    # 1 m from the y face toward the STAR-RIS at (1500, 1500, 20): mean distances 114.35 -> 65.82 m
    # they are still flying at the end (drift = speed), 10 m apart
    assert "| hmcd | 5 | 114.3 -> 65.8 | 5.1 / 5.1 | 2.0 of 2 | 10.0 | 0.0 | 0 (0) |" in text
    assert "(figures/convergence_approach.png)" in text and "| random | 5 |" not in text.split("Where the")[1][:400]


def test_the_report_is_reproducible(rebuilt: tuple[dict[str, Any], Path], tmp_path: Path) -> None:
    written, docs = rebuilt
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(stats, "REPS", 200)
        again = report.build_report(docs.parent / "results", tmp_path)
    assert again["claims"] == written["claims"]
    assert (tmp_path / "results.md").read_text() == (docs / "results.md").read_text()


def test_without_result_files_every_claim_is_not_run(tmp_path: Path) -> None:
    written = report.build_report(tmp_path / "results", tmp_path / "docs")
    assert {row["verdict"] for row in written["claims"]} == {verdicts.NOT_RUN}
    text = (tmp_path / "docs" / "results.md").read_text()
    assert text.count("not run (no result files") == len(report.REPORTED) == len(report.EXPERIMENTS) - 1
    assert not (tmp_path / "docs" / "figures").exists()


def test_a_claim_on_every_algorithm_is_not_reproduced_by_some_of_them(tmp_path: Path) -> None:
    """uav_count with only Random run: its growth with N_M does not make "every algorithm" reproduced."""
    write_experiment(tmp_path / "results", "uav_count", uav_count, algos=["random"], values=[4, 16])
    written = report.build_report(tmp_path / "results", tmp_path / "docs")
    rows = {row["claim"]: row for row in written["claims"] if row["scenario"] == "default"}
    row = rows["Sum rate grows with N_M (every algorithm)"]
    assert row["verdict"] == verdicts.INCONCLUSIVE and "not run: HMCD" in row["measured"]


def _convergence_rows(root: Path, **kwargs: Any) -> dict[str, claims.ClaimRow]:
    write_experiment(root, "convergence", kwargs.pop("truth", convergence), **kwargs)
    configs = claims.configurations("convergence", report.load_results(root)["convergence"])
    return {row.claim: row for row in claims.convergence_claims(configs)}


def test_a_claim_waits_for_runs_that_converged(tmp_path: Path) -> None:
    """The +125% claim holds exactly in the data, but HMCD's evaluation curve still climbs at the end: the
    verdict is "not converged at this budget", and the gate cell says which configuration failed and why."""
    row = _convergence_rows(tmp_path, rising=["hmcd"])["HMCD reward +125% vs MASAC"]
    assert row.verdict == verdicts.NOT_CONVERGED
    assert row.gate.startswith("1 of 2 pass; hmcd: still changing (+")


def test_a_claim_needs_five_seeds_of_each_configuration(tmp_path: Path) -> None:
    rows = _convergence_rows(tmp_path, seeds=(0, 1, 2))
    assert {row.verdict for row in rows.values()} == {verdicts.TOO_FEW_SEEDS}
    assert "hmcd: n=3 < 5" in rows["HMCD reward +125% vs MASAC"].gate


def test_a_learner_below_the_strongest_scripted_reference_has_not_learned(tmp_path: Path) -> None:
    """toward_ris at 150 passes MASAC (100), MADDPG and SAL: every claim that rests on them waits; HMCD's
    gate (225 > 150) still passes."""

    def strong_reference(algo: str, value: float | None) -> dict[str, float]:
        return {**convergence(algo, value), **({"episode_reward": 150.0} if algo == "toward_ris" else {})}

    rows = _convergence_rows(tmp_path, truth=strong_reference, noise=0.0)
    row = rows["HMCD reward +125% vs MASAC"]
    assert row.verdict == verdicts.NOT_CONVERGED
    assert row.gate == "1 of 2 pass; masac: not above toward_ris (100.0 <= 150.0)"


def test_held_out_seeds_are_reported_and_tuning_seeds_shown_apart(tmp_path: Path) -> None:
    """Tuning runs (seeds 0-2 on the episodes from 100000) and held-out runs (seeds 100-104 on the episodes
    from 200000) of one experiment: the claims rest on the held-out runs alone, and each set has its own
    table and the command that remakes it."""
    write_experiment(tmp_path / "results", "convergence", convergence, seeds=(0, 1, 2))
    write_experiment(tmp_path / "results", "convergence", convergence, seeds=range(100, 105), eval_seed_start=200_000)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MPLBACKEND", "Agg")
        patch.setattr(stats, "REPS", 200)
        written = report.build_report(tmp_path / "results", tmp_path / "docs")
    rows = {(row["claim"], row["scenario"]): row for row in written["claims"]}
    row = rows[("HMCD reward +125% vs MASAC", "default")]
    assert row["verdict"] == verdicts.REPRODUCED and row["budget"].endswith("; held-out seeds")
    text = (tmp_path / "docs" / "results.md").read_text()
    assert "Claims and figures use the held-out seeds." in text
    assert f"{report.EVALUATION_SET_TITLES['held-out']} (40 trials):" in text
    assert f"{report.EVALUATION_SET_TITLES['tuning']} (24 trials):" in text
    flags = "--timesteps 1000 --eval-every 100 --eval-episodes 4 --eval-seed-start 200000"
    assert f"--seeds 100 101 102 103 104 {flags}" in text


def test_summary_statistics_group_by_configuration(tmp_path: Path) -> None:
    paths = write_experiment(tmp_path, "uav_count", uav_count, seeds=(0, 1), algos=["hmcd", "random"], values=[4, 8])
    results = [read_result(path) for path in paths]
    summary = stats.summarise_results("uav_count", results, reps=100)
    assert list(summary) == ["hmcd_N_M=4", "hmcd_N_M=8", "random_N_M=4", "random_N_M=8"]
    entry = summary["hmcd_N_M=8"]
    assert entry["algo"] == "hmcd" and entry["value"] == 8.0 and entry["seeds"] == [0, 1]
    assert entry["rate_mbps"]["mean"] == pytest.approx(3.0 * 1.8, rel=0.05)
    assert entry["rate_mbps"]["mean_low"] <= entry["rate_mbps"]["mean"] <= entry["rate_mbps"]["mean_high"]
    assert summary["random_N_M=4"]["timesteps"] == 0


def test_an_experiment_says_which_scenario_its_files_were_made_on(tmp_path: Path) -> None:
    """The scenario label comes from the scenario the result files record: today's default, a fixed override,
    or, for a file made before a default changed, the default of its time (eq. 21's penalty), listed apart
    when mixed."""
    write_experiment(tmp_path, "convergence", convergence, seeds=(0, 1, 2), algos=["hmcd", "random"])
    write_experiment(tmp_path, "uav_count_blocked", uav_count_blocked, seeds=(0, 1, 2), algos=["random"])
    configs = {name: claims.configurations(name, items) for name, items in report.load_results(tmp_path).items()}
    assert claims.scenario_label("convergence", configs["convergence"]) == "default"
    assert claims.scenario_label("uav_count_blocked", configs["uav_count_blocked"]) == "direct_blockage_db=10"
    assert claims.scenario_label("ris_size_blocked", []) == "direct_blockage_db=10"  # no files: the experiment's
    assert claims.scenario_label("convergence_penalty", []) == "area_constraint=penalty, separation_constraint=penalty"
    random = next(c for c in configs["convergence"] if c.label == "random")
    made_earlier = resolved_scenario({"area_constraint": "penalty", "separation_constraint": "penalty"})
    for result in random.results:
        result["scenario"] = made_earlier  # made under the defaults of an earlier commit
    old_defaults = "area_constraint=penalty, separation_constraint=penalty"
    assert claims.scenario_label("convergence", configs["convergence"]) == f"{old_defaults}; default"
    # a variant's own fields (the ablation's STAR-RIS controllers) are its configuration, not the scenario
    write_experiment(
        tmp_path, "ablation", convergence, seeds=(0,), algos=["hmcd", "hmcd_ris_cophase", "hmcd_ris_fixed"]
    )
    ablation = claims.configurations("ablation", report.load_results(tmp_path)["ablation"])
    assert {c.results[0]["scenario"]["ris_controller"] for c in ablation} == {"atso", "cophase", "fixed"}
    assert claims.scenario_label("ablation", ablation) == "default"
    # the commands that remake the files, the older one with the scenario it was made on spelled out
    assert report.commands("convergence", configs["convergence"]) == [
        "python -m experiments sweep convergence --algos hmcd --seeds 0 1 2 --timesteps 1000 --eval-every 100 "
        "--eval-episodes 4",
        "python -m experiments sweep convergence --algos random --seeds 0 1 2 --eval-episodes 4 "
        "--env area_constraint=penalty separation_constraint=penalty",
    ]
    assert report.commands("uav_count_blocked", configs["uav_count_blocked"]) == [
        "python -m experiments sweep uav_count_blocked --algos random --seeds 0 1 2 --values 4 8 12 16 "
        "--eval-episodes 4"
    ]


def test_the_commands_spell_out_a_zoo_value_that_has_changed_since_the_files(tmp_path: Path) -> None:
    """A file trained before a zoo config changed (HMCD's eq. 29 ramp, ``velocity_transition_fraction``, over
    the whole run until hmcd.yml set 0.12) is remade by the command that sets the value it recorded with
    ``--param``; today's files need no flag."""
    write_experiment(tmp_path, "convergence", convergence, seeds=(0, 1, 2), algos=["hmcd", "masac"])
    configs = claims.configurations("convergence", report.load_results(tmp_path)["convergence"])
    hmcd = next(c for c in configs if c.algo == "hmcd")
    plain = "python -m experiments sweep convergence --algos hmcd masac --seeds 0 1 2 --timesteps 1000 --eval-every 100"
    assert report.commands("convergence", configs) == [plain + " --eval-episodes 4"]
    for result in hmcd.results:
        result["hyperparams"]["velocity_transition_fraction"] = 1.0  # as trained before hmcd.yml set it
    assert report.commands("convergence", configs) == [
        "python -m experiments sweep convergence --algos hmcd --seeds 0 1 2 --timesteps 1000 --eval-every 100 "
        "--eval-episodes 4 --param velocity_transition_fraction=1",
        "python -m experiments sweep convergence --algos masac --seeds 0 1 2 --timesteps 1000 --eval-every 100 "
        "--eval-episodes 4",
    ]


def test_files_made_under_other_defaults_are_named_in_their_section_and_above_the_claims(tmp_path: Path) -> None:
    """A configuration whose files record another zoo value (HMCD trained at one update a slot, before
    hmcd.yml set ``train_freq: 2``) or another scenario default is named, with the values its command needs,
    under its table and counted above the claims; today's files are not, nor those of the paper preset, whose
    ``train_freq: 1`` is its own."""
    write_experiment(tmp_path, "convergence", convergence, seeds=(100, 101, 102, 103, 104), algos=["hmcd", "random"])
    write_experiment(tmp_path, "convergence_paper", convergence, seeds=(100, 101, 102, 103, 104), algos=["hmcd"])
    docs = tmp_path / "docs"
    report.build_report(tmp_path, docs)
    assert "Made under other defaults" not in (docs / "results.md").read_text()
    for path in sorted((tmp_path / "convergence" / "hmcd").glob("seed_*/result.json")):
        edit(path, lambda result: result["hyperparams"].update(train_freq=1))
    for path in sorted((tmp_path / "convergence" / "random").glob("seed_*/result.json")):
        edit(path, lambda result: result["scenario"].update(separation_constraint="penalty"))
    report.build_report(tmp_path, docs)
    text = (docs / "results.md").read_text()
    assert (
        "**Made under other defaults** (2 of 2 configurations): hmcd (`--param train_freq=1`); random "
        "(`--env separation_constraint=penalty`)." in text
    )
    assert (
        "The claims read 2 configurations made under other defaults than their experiments declare today "
        "(convergence 2)" in text
    )


def test_the_approach_table_tells_a_held_place_from_a_zig_zag(tmp_path: Path) -> None:
    """Two UAVs on the bottom edge of the STAR-RIS-side face (y = 1450 m, z = 60 m): one still, one flying 6 m
    back and forth along it every slot (flown speed 6 m/s, net drift 0 over the last 20 slots), 0.3 m apart
    on the 21 even slots (closer than D_min = 0.5 m, both on an edge) and at the end, with the evaluation's
    collisions (eq. 17f) averaged over its episodes."""
    write_experiment(tmp_path, "convergence", convergence, seeds=(0,), algos=["hmcd"])
    config = claims.configurations("convergence", report.load_results(tmp_path)["convergence"])[0]
    held = np.array([1500.0, 1450.0, 60.0])
    zig = held + np.array([[0.3, 0.0, 0.0], [6.3, 0.0, 0.0]])[np.arange(41) % 2]  # (41, 3): even slots at +0.3 m
    tracks = np.stack([np.tile(held, (41, 1)), zig], axis=1)  # (41, 2, 3)
    result = dict(config.results[0])
    result["tracks"] = {"seed": 100_000, "uav_positions": tracks.tolist()}
    result["episodes"] = [{**row, "collisions": float(i % 2)} for i, row in enumerate(result["episodes"])]
    held_config = claims.Config(config.label, config.algo, config.value, [result])
    _, table = report.approach("convergence", [held_config], tmp_path)
    # both 64.0 m from (1500, 1500, 20) at the first and last slot; the two UAVs' mean speed 3 m/s, drift 0
    assert table[2] == "| hmcd | 1 | 64.0 -> 64.0 | 3.0 / 0.0 | 2.0 of 2 | 0.3 | 0.5 | 21 (21) |"
    tracks[:, :, 2] += 1.0  # 1 m above the floor: on one face only, no longer on an edge
    result["tracks"] = {"seed": 100_000, "uav_positions": tracks.tolist()}
    assert report.approach("convergence", [held_config], tmp_path)[1][2].endswith("| 21 (0) |")
