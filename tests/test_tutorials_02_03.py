"""Tutorials 02 (custom scenario and STAR-RIS controller) and 03 (ablations, PettingZoo through SuperSuit):
each runs top to bottom as a notebook and as a script on a tiny budget, and its jupytext pair is in sync."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

TUTORIALS = Path(__file__).resolve().parent.parent / "tutorials"
NAMES = ["02_custom_scenario_and_controller", "03_ablations_and_pettingzoo"]
#: Small budgets for the tests (the tutorials' own defaults are larger).
BUDGET = {"SB3_HMCD_TUTORIAL_TIMESTEPS": "150", "SB3_HMCD_TUTORIAL_EPISODES": "2", "WANDB_MODE": "offline"}
#: What each tutorial must print (its results, not just that it ran).
EXPECTED = {
    NAMES[0]: [
        "ris_controller choices: ['atso', 'cophase', 'random', 'fixed', 'maxmin', 'logged_cophase']",
        "80 slot problems recorded",
        "rejected: ris_rows must be in [1, 1024]",
        "maxmin ",
        "viewer episodes/maxmin.html",
    ],
    NAMES[1]: [
        "training budget: 150 slots per run",
        "CentralisedCritic",
        "n_critics 1",
        "velocity transition False",
        "2 vector entries (one per UAV)",
        "SuperSuit + SAC (shared): reward",
    ],
}


def _sources(notebook: nbformat.NotebookNode) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source.strip()) for cell in notebook.cells]


@pytest.mark.parametrize("name", NAMES)
def test_notebook_and_script_are_paired(name: str) -> None:
    """Edit either file and run ``jupytext --sync tutorials/<name>.py`` to update the other."""
    notebook = nbformat.read(TUTORIALS / f"{name}.ipynb", as_version=4)
    assert _sources(jupytext.read(TUTORIALS / f"{name}.py")) == _sources(notebook)
    assert all(not cell.get("outputs") for cell in notebook.cells), "commit the notebook without outputs"


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for key, value in BUDGET.items():
        monkeypatch.setenv(key, value)
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.read(TUTORIALS / f"{name}.ipynb", as_version=4)
    client = NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs]
    text = "\n".join(output.get("text", "") for output in outputs)
    for expected in EXPECTED[name]:
        assert expected in text, expected
    assert any("image/png" in output.get("data", {}) for output in outputs), "the plot cell drew nothing"


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_script_runs(name: str, tmp_path: Path) -> None:
    env = {**os.environ, **BUDGET, "MPLBACKEND": "Agg"}
    result = subprocess.run(
        [sys.executable, str(TUTORIALS / f"{name}.py")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    for expected in EXPECTED[name]:
        assert expected in result.stdout, expected
