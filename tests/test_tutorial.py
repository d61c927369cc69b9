"""The quick-start tutorial runs top to bottom (tiny budget), and its jupytext pair is in sync."""

from __future__ import annotations

from pathlib import Path

import jupytext
import nbformat
import pytest
from nbclient import NotebookClient

TUTORIALS = Path(__file__).resolve().parent.parent / "tutorials"
NOTEBOOK = TUTORIALS / "01_quickstart.ipynb"
SCRIPT = TUTORIALS / "01_quickstart.py"


def _sources(notebook: nbformat.NotebookNode) -> list[tuple[str, str]]:
    return [(cell.cell_type, cell.source.strip()) for cell in notebook.cells]


def test_notebook_and_script_are_paired() -> None:
    """Edit either file and run ``jupytext --sync tutorials/01_quickstart.py`` to update the other."""
    assert _sources(jupytext.read(SCRIPT)) == _sources(nbformat.read(NOTEBOOK, as_version=4))


def test_notebook_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SB3_HMCD_TUTORIAL_TIMESTEPS", "150")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    resources = {"metadata": {"path": str(tmp_path)}}  # the kernel's working folder
    client = NotebookClient(notebook, timeout=300, kernel_name="python3", resources=resources)
    client.execute()
    text = "\n".join(
        output.get("text", "") for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs
    )
    assert "training budget: 150 slots" in text
    assert "sum rate" in text and "HMCD" in text and "RandomAgent" in text
    images = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})]
    assert images, "the plot cell drew nothing"
