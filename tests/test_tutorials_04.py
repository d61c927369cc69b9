"""Tutorial 04 (a paper figure through the sweep runner: a tiny local Ray sweep, the statistics, the report,
the 3D viewer): it runs top to bottom as a notebook and as a script, writes only under its temporary
folder, and its jupytext pair is in sync."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

from experiments import claims
from star_ris_uvaa.episode import load_episode

ROOT = Path(__file__).resolve().parent.parent
TUTORIALS = ROOT / "tutorials"
NAME = "04_sweeps_and_results"
#: Repository folders the tutorial must leave alone (it writes under a temporary folder only).
WATCHED = ["results", "runs", "docs", "tutorials", "logs", "episodes"]
#: What the tutorial must print (its results, not just that it ran).
EXPECTED = [
    "python -m experiments sweep convergence --quick --seeds 0 1 --algos hmcd random hover --workers 2",
    "hmcd_seed0: finished, evaluation reward",
    "convergence: 6/6 trials finished",
    "hmcd" + " " * 18 + "2 ",  # n seeds
    "HMCD vs Random, relative gain of the mean reward:",
    ", Welch p = ",
    f"{len(claims.all_claims({}))} claims, 1 checked by these result files:",
    "| Convergence ranking (final reward)",
    "## convergence (Fig. 2(c))",
    "| hover | - | 2 | 0 |",
    "| hmcd | - | 2 | 100 |",
    "figures: ['convergence.png', 'convergence_trajectories.png', 'convergence_profiles.png', "
    "'convergence_approach.png']",
    "episode episode_0000.npz: 20 slots, 2 UAVs",
]


def _sources(notebook: nbformat.NotebookNode) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source.strip()) for cell in notebook.cells]


def _repository_state() -> str:
    """Tracked changes and untracked or ignored files under :data:`WATCHED` (``__pycache__`` aside)."""
    out = subprocess.run(
        ["git", "status", "--porcelain", "--ignored", "--untracked-files=all", "--", *WATCHED],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return "\n".join(line for line in out.splitlines() if "__pycache__" not in line)


def _check_output(text: str, parent: Path) -> None:
    for expected in EXPECTED:
        assert expected in text, expected
    (folder,) = parent.glob("sb3_hmcd_tutorial04_*")
    assert f"output folder: {folder}" in text
    assert f"viewer: {folder / 'episodes' / 'toward_ris.html'}" in text
    assert "Plotly.newPlot" in (folder / "episodes" / "toward_ris.html").read_text()
    assert len(list((folder / "results" / "convergence").glob("*/seed_*/result.json"))) == 6
    assert (folder / "docs" / "results.md").is_file() and (folder / "docs" / "figures" / "convergence.png").is_file()
    assert load_episode(folder / "episodes" / "episode_0000.npz").n_slots == 20
    assert re.search(
        r"\| Convergence ranking .*\| \*\*too few seeds\*\* \|",
        text,  # two seeds: not judged
    )


def test_notebook_and_script_are_paired() -> None:
    """Edit either file and run ``jupytext --sync tutorials/04_sweeps_and_results.py`` to update the other."""
    notebook = nbformat.read(TUTORIALS / f"{NAME}.ipynb", as_version=4)
    assert _sources(jupytext.read(TUTORIALS / f"{NAME}.py")) == _sources(notebook)
    assert all(not cell.get("outputs") for cell in notebook.cells), "commit the notebook without outputs"


def test_notebook_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = _repository_state()
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("SB3_HMCD_TUTORIAL_DIR", str(tmp_path))
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    # The kernel runs in a scratch folder outside the repository: the root goes on its path.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    notebook = nbformat.read(TUTORIALS / f"{NAME}.ipynb", as_version=4)
    (tmp_path / "cwd").mkdir()
    client = NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path / "cwd")}}
    )
    client.execute()
    outputs = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs]
    _check_output("\n".join(output.get("text", "") for output in outputs), tmp_path)
    assert any("image/png" in output.get("data", {}) for output in outputs), "the figure cell drew nothing"
    assert not list((tmp_path / "cwd").iterdir()), "the tutorial wrote into its working folder"
    assert _repository_state() == before, "the tutorial wrote into the repository"


@pytest.mark.slow
def test_script_runs(tmp_path: Path) -> None:
    before = _repository_state()
    env = {**os.environ, "SB3_HMCD_TUTORIAL_DIR": str(tmp_path), "WANDB_MODE": "offline", "MPLBACKEND": "Agg"}
    env.pop("RAY_ADDRESS", None)
    (tmp_path / "cwd").mkdir()
    result = subprocess.run(
        [sys.executable, str(TUTORIALS / f"{NAME}.py")],
        cwd=tmp_path / "cwd",
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    _check_output(result.stdout, tmp_path)
    assert not list((tmp_path / "cwd").iterdir()), "the tutorial wrote into its working folder"
    assert _repository_state() == before, "the tutorial wrote into the repository"
