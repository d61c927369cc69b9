"""The README's headline table is the committed result files' (experiments.headline)."""

from __future__ import annotations

from pathlib import Path

import pytest
from result_fixtures import write_experiment

from experiments import headline
from experiments.commands import headline as headline_command


def test_the_readme_table_is_the_committed_result_files() -> None:
    assert headline_command.main(["--check"]) == 0, "run python -m experiments headline"


def test_the_table_comes_from_held_out_files_when_there_are_any(tmp_path: Path) -> None:
    def truth(algo: str, value: float | None) -> dict[str, float]:
        reward = {"hmcd": 400.0, "masac": 380.0, "toward_ris": 290.0, "hover": 190.0}.get(algo, 170.0)
        return {"episode_reward": reward, "rate_mbps": 5.0, "energy_kj": 130.0}

    algos = ["hmcd", "masac", "toward_ris", "hover"]
    write_experiment(tmp_path, "convergence", truth, seeds=(0, 1, 2), algos=algos, noise=0.0)
    tuning = headline.headline(tmp_path)
    assert "tuning seeds 0-2 (evaluation episodes 100000-100003)" in tuning
    assert "| HMCD | 3 | 400.0 [400.0, 400.0] | 5.00 | 130.0 | n=3 < 5 |" in tuning
    write_experiment(tmp_path, "convergence", truth, seeds=range(100, 105), algos=algos, eval_seed_start=200_000)
    held_out = headline.headline(tmp_path)
    assert "held-out seeds 100-104 (evaluation episodes 200000-200003)" in held_out
    assert "| HMCD | 5 | 4" in held_out and "| pass |" in held_out
    assert "| toward_ris (scripted) | 5 |" in held_out


def test_the_block_needs_its_markers(tmp_path: Path) -> None:
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n{headline.START}\nold\n{headline.END}\nrest\n")
    expected = f"# title\n{headline.START}\nnew\n{headline.END}\nrest\n"
    assert headline.replace_block(readme.read_text(), "new") == expected
    with pytest.raises(ValueError, match="needs the markers"):
        headline.replace_block("# no markers\n", "new")
    assert headline_command.main(["--readme", str(readme), "--results", str(tmp_path / "none"), "--check"]) == 1
