"""Checks of what a user hands the envs at run time: actions and seeds (the config checks itself)."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

__all__ = ["checked_seed", "real_array"]


def real_array(value: Any, name: str = "action") -> np.ndarray:
    """``value`` as a float array, refusing anything that is not real numbers.

    ``np.asarray(value, dtype=float)`` would drop the imaginary part of a complex action (with only a
    ``ComplexWarning``) and parse strings; here integers and floats pass, everything else raises.

    :param value: array-like of numbers.
    :param name: what ``value`` is, for the error message.
    :raises ValueError: for complex, string, boolean or object entries.
    """
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold real numbers (int or float), got dtype {array.dtype}")
    return array.astype(float, copy=False)


def checked_seed(seed: Any) -> int | None:
    """A seed by Gymnasium's rules, as a Python ``int``: None or an integer >= 0 (numpy integers included).

    :raises ValueError: for a negative, boolean, float or non-numeric seed.
    """
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral):
        raise ValueError(
            f"seed must be None or a non-negative integer (int or numpy integer), got {seed!r} "
            f"of type {type(seed).__name__}"
        )
    if seed < 0:
        raise ValueError(f"seed must be None or a non-negative integer, got {seed!r}")
    return int(seed)
