"""``best_scripted`` with one parameter changed (experiments/reference_ablation.py): settings, file and table."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from experiments import reference_ablation
from experiments.commands import references as references_command

TINY = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 6}


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(reference_ablation.SCENARIOS, "tiny", TINY)
    return "tiny"


def test_settings_are_parsed_by_type_and_checked_against_the_family() -> None:
    assert reference_ablation.parse_setting("separation_yield=false") == ("separation_yield", False)
    assert reference_ablation.parse_setting("separation_yield=True") == ("separation_yield", True)
    assert reference_ablation.parse_setting("spacing_m=0.75") == ("spacing_m", 0.75)
    assert reference_ablation.parse_setting("shape=fixed") == ("shape", "fixed")
    with pytest.raises(ValueError, match="FIELD=VALUE with FIELD one of"):
        reference_ablation.parse_setting("spacing_m")
    with pytest.raises(ValueError, match="FIELD=VALUE with FIELD one of"):
        reference_ablation.parse_setting("wingspan=3")
    with pytest.raises(ValueError, match="separation_yield must be a bool"):
        reference_ablation.parse_setting("separation_yield=maybe")
    with pytest.raises(ValueError, match="spacing_m must be a number in"):
        reference_ablation.parse_setting("spacing_m=-1")


@pytest.mark.filterwarnings("ignore:.*best_scripted.*")
def test_an_unchanged_setting_differs_by_nothing_and_a_changed_one_is_kept_beside_it(tiny: str, tmp_path: Path) -> None:
    same = reference_ablation.measure_ablation(tiny, "separation_yield", True, episodes=2, folder=tmp_path)
    for label, start in reference_ablation.EPISODE_SETS.items():
        assert same[label]["seeds"] == [start, start + 1]
        assert same[label]["changed"] == same[label]["best_scripted"]  # the same policy, bit for bit
    fixed = reference_ablation.measure_ablation(tiny, "shape", "fixed", episodes=2, folder=tmp_path)
    data = json.loads(reference_ablation.ablation_file("shape", tmp_path).read_text())
    assert list(data["entries"]) == ["tiny, shape=fixed"]
    assert data["entries"]["tiny, shape=fixed"] == json.loads(json.dumps(fixed))
    assert fixed["best_scripted"] == {"shape": "coherent"} and fixed["changed"] == {"shape": "fixed"}
    assert fixed["tuning"]["changed"] != fixed["tuning"]["best_scripted"]
    table = reference_ablation.ablation_report("shape", tmp_path)
    difference = np.subtract(fixed["held_out"]["changed"], fixed["held_out"]["best_scripted"]).mean()
    assert "| tiny | coherent -> fixed | held-out 200000-200001 |" in table
    assert f"{difference:+.1f} [" in table
    again = reference_ablation.measure_ablation(tiny, "shape", "fixed", episodes=2, folder=tmp_path)
    assert again["held_out"] == fixed["held_out"]  # a rerun replaces its entry with the same numbers
    assert list(json.loads(reference_ablation.ablation_file("shape", tmp_path).read_text())["entries"]) == [
        "tiny, shape=fixed"
    ]


def test_bad_arguments_name_what_is_wrong(tiny: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="scenario must be one of"):
        reference_ablation.measure_ablation("nowhere", "shape", "fixed", folder=tmp_path)
    with pytest.raises(ValueError, match="episodes must be >= 2"):
        reference_ablation.measure_ablation(tiny, "shape", "fixed", episodes=1, folder=tmp_path)
    for argv, message in [
        (["ablate"], "ablate needs --set FIELD=VALUE"),
        (["ablate", "--set", "wingspan=3"], "FIELD one of"),
        (["ablate", "--set", "shape=fixed", "--episodes", "1"], "--episodes must be >= 2 for ablate"),
    ]:
        with pytest.raises(SystemExit):
            references_command.main(argv)
        assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
