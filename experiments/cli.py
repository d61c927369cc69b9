"""Command-line parsing shared by the experiment and benchmark commands.

Every command that takes scenario or hyperparameter overrides (the verbs ``train``, ``episode``, ``figure``,
``sweep``, ``trial`` and ``landscape`` of ``python -m experiments``, and ``benchmarks.bench_render``) reads its
``key=value`` words with :func:`parse_overrides`; each verb's ``--help`` text is :func:`verb_help`'s.
"""

from __future__ import annotations

import ast
import re
from typing import Any

#: reST markup in docstrings: a role with its target (``:func:`x```, ``:class:`~a.B```), double backticks.
_ROLE = re.compile(r":[a-z]+:`~?([^`<]*?)(?:\s*<[^>]*>)?`")
_LITERAL = re.compile(r"``([^`]*)``")


def plain_text(doc: str | None) -> str:
    """A module docstring as a command's ``--help`` shows it: reST roles reduced to their target's name (with
    a leading ``~``, its last part), double backticks removed, and a literal block's double colon shown as
    one (tests/test_cli_help.py has examples)."""

    def role(match: re.Match[str]) -> str:
        target = match.group(1)
        return target.rsplit(".", 1)[-1] if match.group(0).startswith(":") and "`~" in match.group(0) else target

    return _LITERAL.sub(r"\1", _ROLE.sub(role, doc or "")).replace("::\n", ":\n")


def verb_help(library_doc: str | None, command_doc: str | None) -> str:
    """A verb's ``--help`` text, as plain text: its library module's docstring (what the work is), then its
    command module's (:mod:`experiments.commands`) after the first paragraph (the usage)."""
    usage = (command_doc or "").strip().split("\n\n", 1)[1:]
    return plain_text("\n\n".join([(library_doc or "").strip(), *usage]))


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["n_uavs=4", "steering='none'"]`` -> ``{"n_uavs": 4, "steering": "none"}``."""
    overrides: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"override {item!r} is not of the form key=value")
        try:
            overrides[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            overrides[key] = value
    return overrides
