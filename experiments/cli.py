"""Command-line parsing shared by the experiment and benchmark commands.

Every command that takes scenario or hyperparameter overrides (``python -m experiments.main_job``,
``experiments.one_episode``, ``experiments.paper``, ``experiments.sweep``, ``experiments.trial``,
``benchmarks.bench_render``) reads its ``key=value`` words with :func:`parse_overrides`.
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
