"""Shared pytest fixtures, generic enough for every test module."""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
import pytest

SMALL_SCENARIO: dict[str, Any] = {"n_uavs": 3, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
"""A scenario small enough for API and behaviour tests that do not need the paper's defaults."""


@pytest.fixture
def rng(request: pytest.FixtureRequest) -> np.random.Generator:
    """A generator seeded from the test's node id: reproducible run to run, different between tests."""
    return np.random.default_rng(zlib.crc32(request.node.nodeid.encode()))


@pytest.fixture
def small_scenario() -> dict[str, Any]:
    """Keyword overrides of a small scenario (a fresh copy per test)."""
    return dict(SMALL_SCENARIO)
