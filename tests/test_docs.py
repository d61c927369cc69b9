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
