"""The split of the causal oracle's margin (experiments/oracle_parts.py): its file, resume and table."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from experiments import oracle_parts
from experiments.commands import references as references_command

TINY = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 6}


@pytest.fixture
def tiny(monkeypatch: pytest.MonkeyPatch) -> str:
    monkeypatch.setitem(oracle_parts.SCENARIOS, "tiny", TINY)
    return "tiny"


@pytest.mark.filterwarnings("ignore:.*best_scripted.*")
def test_the_parts_file_holds_each_search_beside_best_scripted_and_resumes(
    tiny: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = oracle_parts.measure_parts(tiny, episodes=2, draws=1, folder=tmp_path)
    data = json.loads(oracle_parts.parts_file(tiny, tmp_path).read_text())
    assert data == json.loads(json.dumps(result))
    assert list(data["parts"]) == list(oracle_parts.PARTS)
    assert data["best_scripted"]["seeds"] == [200000, 200001]
    for rows in data["parts"].values():
        assert rows["seeds"] == [200000, 200001] and len(rows["episode_reward"]) == 2
    assert data["parts"]["causal_atso_moves"]["mean_excitation"] == 1.0

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("a finished part ran again")

    monkeypatch.setattr(oracle_parts, "oracle_rows", refuse)
    again = oracle_parts.measure_parts(tiny, episodes=2, draws=1, folder=tmp_path)
    assert again["parts"] == data["parts"]

    table = oracle_parts.parts_report(tiny, tmp_path).splitlines()
    rows = [line for line in table if line.startswith("| ") and "oracle's search" not in line]
    assert len(rows) == 3
    whole = np.subtract(data["parts"]["causal_atso"]["episode_reward"], data["best_scripted"]["episode_reward"])
    assert f"{whole.mean():+.1f}" in rows[0] and "| 100% |" in rows[0]


def test_bad_parts_arguments_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="scenario must be one of"):
        oracle_parts.measure_parts("nowhere", episodes=2, folder=tmp_path)
    with pytest.raises(ValueError, match="episodes must be >= 2"):
        oracle_parts.measure_parts("default", episodes=1, folder=tmp_path)
    for argv, message in (
        (["parts", "--episodes", "1"], "--episodes must be >= 2"),
        (["parts", "--draws", "0"], "--draws must be >= 1"),
    ):
        with pytest.raises(SystemExit):
            references_command.main(argv)
        assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
