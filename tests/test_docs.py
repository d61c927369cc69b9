"""The generated documentation stays in sync with the code it documents."""

from __future__ import annotations

from pathlib import Path

from star_ris_uvaa.config import config_table_markdown

ROOT = Path(__file__).resolve().parent.parent


def test_config_docs_list_every_field_as_the_code_does() -> None:
    text = (ROOT / "docs" / "config.md").read_text()
    table = config_table_markdown()
    assert table in text, (
        "docs/config.md is out of date; regenerate its table with star_ris_uvaa.config.config_table_markdown()"
    )


DOCS = ROOT / "docs"


def _toctree_entries(page: Path) -> list[str]:
    """The entries of every MyST ``{toctree}`` block of ``page`` (options skipped)."""
    entries: list[str] = []
    inside = False
    for line in page.read_text().splitlines():
        if line.startswith("```{toctree}"):
            inside = True
        elif inside and line.startswith("```"):
            inside = False
        elif inside and line.strip() and not line.startswith(":"):
            entries.append(line.strip())
    return entries


def test_site_index_lists_every_docs_page_and_the_tutorials() -> None:
    entries = _toctree_entries(DOCS / "index.md")
    pages = {p.stem for p in DOCS.glob("*.md")} - {"index"}
    assert pages - set(entries) == set(), "docs/index.md's toctrees miss these pages"
    assert set(entries) - pages - {"tutorials/*", "api/index"} == set(), "docs/index.md lists pages that do not exist"
    assert "tutorials/*" in entries
    notebooks = sorted(p.name for p in (ROOT / "tutorials").glob("*.ipynb"))
    shown = sorted(p.name for p in (DOCS / "tutorials").glob("*.ipynb"))
    assert shown == notebooks, "docs/tutorials/ needs one symlink per tutorials/*.ipynb"


def test_docs_symlinks_point_into_the_repository() -> None:
    links = [p for p in DOCS.rglob("*") if p.is_symlink()]
    assert {p.name for p in links} >= {"CHANGELOG.md", "LICENSE", "CITATION.cff"}
    for link in links:
        target = link.resolve()
        assert target.is_file(), f"{link.relative_to(ROOT)} is dangling"
        assert ROOT in target.parents, f"{link.relative_to(ROOT)} points outside the repository"


def test_api_reference_lists_the_three_packages() -> None:
    text = (DOCS / "api" / "index.md").read_text()
    for package in ("star_ris_uvaa", "sb3_hmcd", "experiments"):
        assert f"\n   {package}\n" in text, f"docs/api/index.md's autosummary misses {package}"


REFERENCES = """\
# References

```{eval-rst}
.. automodule:: star_ris_uvaa.physics.geometry

.. automodule:: star_ris_uvaa.reward

.. py:currentmodule:: star_ris_uvaa.reward

Exact :func:`star_ris_uvaa.reward.reward_terms`, short :func:`penalty_weight`, a constant without a doc
comment :data:`TERM_NAMES`, relative :func:`physics.geometry.cosine_similarity` (imported by the module),
another library's :class:`numpy.ndarray`; broken: :func:`star_ris_uvaa.reward.no_such_function` and
:data:`NO_SUCH_CONSTANT`.
```
"""


def test_the_build_warns_on_each_broken_project_reference_and_on_no_other(tmp_path: Path) -> None:
    """docs/conf.py's nitpicky settings on a small page: the references the docstrings write resolve, the two
    broken ones are reported (``make docs`` turns each warning into a failure), other libraries' are let be."""
    import io

    from sphinx.application import Sphinx

    source = tmp_path / "source"
    source.mkdir()
    (source / "index.md").write_text(REFERENCES)
    warnings = io.StringIO()
    app = Sphinx(
        srcdir=source,
        confdir=DOCS,
        outdir=tmp_path / "out",
        doctreedir=tmp_path / "doctrees",
        buildername="text",
        status=None,
        warning=warnings,
        freshenv=True,
        confoverrides={"project_xref_check_pages": False},
    )
    app.build()
    lines = [line for line in warnings.getvalue().splitlines() if "WARNING" in line]
    missing = {line.split("reference target not found: ")[-1].split(" [")[0] for line in lines}
    assert missing == {"star_ris_uvaa.reward.no_such_function", "NO_SUCH_CONSTANT"}, lines
