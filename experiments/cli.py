"""Command-line parsing shared by the experiment and benchmark commands.

Every command that takes scenario or hyperparameter overrides (``python -m experiments.main_job``,
``experiments.one_episode``, ``experiments.paper``, ``experiments.sweep``, ``experiments.trial``,
``benchmarks.bench_render``) reads its ``key=value`` words with :func:`parse_overrides`.
"""

from __future__ import annotations

import ast
from typing import Any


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
