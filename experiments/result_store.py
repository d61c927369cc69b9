"""How one trial's result is kept on disk: ``result.json`` and its series beside it.

A result (what :func:`experiments.trial.run_trial` returns) holds four series, most of its size: the
evaluation ``episodes``, the periodic evaluations of its ``curve``, the per-episode training ``history`` and
the ``tracks`` of its first evaluation episode (positions per slot). On disk they are a sidecar,
:data:`SERIES` (``series.json.xz``) in the same folder; ``result.json`` (indented JSON: the spec, the
scenario, the configuration, the ``summary`` of the episodes, timings) records it by name, SHA-256 of its
bytes and format::

    "series_file": {"name": "series.json.xz", "sha256": "<64 hex digits>", "format": 2}

The sidecar (format :data:`SERIES_FORMAT`) is xz (the standard library's ``lzma``, preset 6) of compact JSON
with sorted keys, one object per series, so the same series always give the same bytes:

- ``episodes`` and ``curve``: one list per field, the rows' values exactly as they are (a field a row lacks
  is ``null``);
- ``history``: per metric ``{"exponent": e, "values": [k, ...]}``, each value the integer ``k`` of
  ``k * 10**e``: exactly where every value of the metric has at most :data:`HISTORY_DECIMALS` decimals (the
  training reward the report reads, the QoS rate, the counts), else with ``e`` giving the metric's largest
  magnitude in the run :data:`HISTORY_DIGITS` significant digits (a rate near 5 Mbit/s to 1e-4 Mbit/s, an
  energy near 130 kJ to 0.01 kJ); trailing zeros are dropped into ``e`` (whole numbers stay whole), and a
  value that is not a finite number is kept as it is, for the reader to refuse;
- ``tracks``: ``seed`` as it is; each array of :data:`TRACK_DECIMALS` (a finite numeric array) as
  ``{"decimals": d, "deltas": [...]}``, its values in units of ``10**-d`` (the centimetre for positions, as
  the trial records them), each slot's difference from the one before (the first from zero), the slot axis
  last; any other value as it is.

:func:`write_result` writes both through :func:`sb3_hmcd.common.model_files.atomic_file`, the sidecar first
and ``result.json`` last, so a killed process never leaves a ``result.json`` whose sidecar is missing;
:func:`read_series` is the one loader of a sidecar, and every reader gets the series through it
(:func:`experiments.result_files.read_result` puts them back into the result). Files of an earlier format
are refused; :mod:`experiments.results_format` converts them.
"""

from __future__ import annotations

import hashlib
import json
import lzma
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sb3_hmcd.common.model_files import atomic_file

#: A result file's name, and that of its sidecar.
RESULT = "result.json"
SERIES = "series.json.xz"
#: The sidecar's format, recorded beside its name: a reader accepts this one only.
SERIES_FORMAT = 2
#: The field of ``result.json`` that records the sidecar, and the fields of a result kept in it.
SERIES_FILE = "series_file"
SERIES_FIELDS = ("episodes", "curve", "tracks", "history")
#: Significant digits kept of each training-history metric's largest magnitude in a run, unless the metric's
#: values have at most :data:`HISTORY_DECIMALS` decimals (the training reward, which SB3's ``Monitor`` rounds
#: to 6; the QoS rate; the counts): those are kept exactly.
HISTORY_DIGITS = 5
HISTORY_DECIMALS = 6
#: The tracks kept as integers, with their decimals: positions (m) to the centimetre, the excitation
#: weights to the thousandth (those :func:`experiments.trial.run_trial` records).
TRACK_DECIMALS = {"uav_positions": 2, "user_positions": 2, "excitation": 3}
#: The series stored as one list per field.
COLUMNS = ("episodes", "curve")


class ResultFileError(ValueError):
    """One or more result files that cannot be used; the message names each file and what is wrong.

    :ivar problems: ``(path, problem)`` pairs, one per file at fault (a problem between two files names
        the other one in its text).
    """

    def __init__(self, problems: Sequence[tuple[Path, str]]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(f"{path}: {problem}" for path, problem in self.problems))


class OlderFormatError(ResultFileError):
    """A result file of an older format (inline series, an earlier sidecar, a field not recorded yet):
    ``python -m experiments results-format`` converts it (:mod:`experiments.results_format`)."""


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def fixed_point(
    values: Sequence[Any], digits: int = HISTORY_DIGITS, decimals: int = HISTORY_DECIMALS
) -> dict[str, Any]:
    """``values`` as ``{"exponent": e, "values": [k, ...]}`` (each finite value ``k * 10**e``, see the module
    docstring); :func:`from_fixed_point` gives them back. Encoding what it gives back gives the same object.

    :param digits: significant digits kept of the largest magnitude ...
    :param decimals: ... unless every value has at most this many decimals: then exactly.
    """
    finite = [v for v in values if _finite(v)]
    largest = max((abs(v) for v in finite), default=0.0)
    exponent = int(f"{largest:.{digits - 1}e}".split("e")[1]) - digits + 1 if largest else 0
    if all(round(v * 10**decimals) / 10**decimals == v for v in finite):
        exponent = -decimals

    def scaled(value: float) -> int:
        return round(value * 10**-exponent) if exponent <= 0 else round(value / 10**exponent)

    ints = [scaled(v) if _finite(v) else v for v in values]
    whole = [k for k in ints if _finite(k)]
    while any(whole) and all(k % 10 == 0 for k in whole):
        ints = [k // 10 if _finite(k) else k for k in ints]
        whole, exponent = [k // 10 for k in whole], exponent + 1
    return {"exponent": exponent, "values": ints}


def from_fixed_point(stored: Mapping[str, Any]) -> list[Any]:
    """The values of a :func:`fixed_point` object: each integer ``k`` as the float ``k * 10**e``, anything
    else as it is.

    :raises ValueError: for an object that is not one.
    """
    exponent, values = stored.get("exponent"), stored.get("values")
    if not isinstance(exponent, int) or isinstance(exponent, bool) or not isinstance(values, list):
        raise ValueError("not an object of an integer 'exponent' and a list of 'values'")

    def value(k: Any) -> Any:
        if not isinstance(k, int) or isinstance(k, bool):
            return k
        return k / 10**-exponent if exponent < 0 else float(k * 10**exponent)

    return [value(k) for k in values]


def _columns(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Any]]:
    keys = sorted({key for row in rows for key in row})
    return {key: [row.get(key) for row in rows] for key in keys}


def _rows(columns: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    lengths = {len(column) for column in columns.values() if isinstance(column, list)}
    if len(lengths) > 1 or not all(isinstance(column, list) for column in columns.values()):
        raise ValueError("not an object of lists of one length")
    count = lengths.pop() if lengths else 0
    return [{key: column[i] for key, column in columns.items() if column[i] is not None} for i in range(count)]


def _track(key: str, value: Any) -> Any:
    decimals = TRACK_DECIMALS.get(key)
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return value
    if decimals is None or array.ndim == 0 or not np.isfinite(array).all():
        return value
    ints = np.rint(array * 10**decimals).astype(np.int64)
    deltas = np.diff(ints, axis=0, prepend=0)
    return {"decimals": decimals, "deltas": np.moveaxis(deltas, 0, -1).tolist()}


def _from_track(value: Any) -> Any:
    if not isinstance(value, Mapping):
        return value
    decimals, deltas = value.get("decimals"), np.asarray(value.get("deltas"))
    if (
        not isinstance(decimals, int)
        or isinstance(decimals, bool)
        or not (deltas.dtype.kind in "iu" or not deltas.size)
    ):
        raise ValueError("a track that is not an object of integer 'decimals' and integer 'deltas'")
    ints = np.cumsum(np.moveaxis(deltas.astype(np.int64), -1, 0), axis=0)
    return (ints / 10**decimals).tolist()


def encode_series(series: Mapping[str, Any]) -> dict[str, Any]:
    """The sidecar's JSON object for a result's :data:`SERIES_FIELDS` (the module docstring);
    :func:`decode_series` gives them back, with the history and tracks at their stored precision."""
    stored: dict[str, Any] = {key: _columns(series[key]) for key in COLUMNS if key in series}
    if "history" in series:
        columns = _columns(series["history"])
        stored["history"] = {key: fixed_point(column) for key, column in columns.items()}
    if "tracks" in series:
        tracks = series["tracks"]
        stored["tracks"] = {k: _track(k, v) for k, v in tracks.items()} if isinstance(tracks, Mapping) else tracks
    return stored


def decode_series(stored: Mapping[str, Any]) -> dict[str, Any]:
    """The series of a sidecar's JSON object (:func:`encode_series`).

    :raises ValueError: naming the series that is not in the sidecar's format.
    """
    series: dict[str, Any] = {}
    for key, value in stored.items():
        try:
            if not isinstance(value, Mapping):
                raise ValueError("not an object")
            if key in COLUMNS:
                series[key] = _rows(value)
            elif key == "history":
                series[key] = _rows({metric: from_fixed_point(column) for metric, column in value.items()})
            else:
                series[key] = {k: _from_track(v) if k in TRACK_DECIMALS else v for k, v in value.items()}
        except (ValueError, TypeError, AttributeError) as error:
            raise ValueError(f"{key}: {error}") from error
    return series


def series_bytes(series: Mapping[str, Any]) -> bytes:
    """The sidecar's bytes for ``series``: the same series always give the same bytes.

    :param series: the result's :data:`SERIES_FIELDS` (``history``; the others where it has them).
    """
    text = json.dumps(encode_series(series), sort_keys=True, separators=(",", ":"), default=str)
    return lzma.compress(text.encode(), format=lzma.FORMAT_XZ, preset=6)


def result_bytes(result: Mapping[str, Any]) -> tuple[bytes, bytes]:
    """``(result.json, sidecar)`` bytes of a result holding its series: the :data:`SERIES_FIELDS` go to the
    sidecar and its record takes the place of the first of them among the fields (an earlier record is
    replaced).

    :param result: a result with a ``history`` list (and the other series, optional).
    """
    sidecar = series_bytes({key: result[key] for key in SERIES_FIELDS if key in result})
    entry = {"name": SERIES, "sha256": hashlib.sha256(sidecar).hexdigest(), "format": SERIES_FORMAT}
    record: dict[str, Any] = {}
    for key, value in result.items():
        if key in SERIES_FIELDS:
            record.setdefault(SERIES_FILE, entry)
        elif key != SERIES_FILE:
            record[key] = value
    return (json.dumps(record, indent=1, default=str) + "\n").encode(), sidecar


def write_result(path: Path, result: Mapping[str, Any]) -> None:
    """Write ``result`` as ``path`` (a ``result.json``) and its sidecar beside it, sidecar first, each
    atomically; a file whose bytes would not change is left as it is.

    :param path: the result file.
    :param result: a result with a ``history`` list (:func:`result_bytes`).
    """
    record, sidecar = result_bytes(result)
    for target, data in ((path.parent / SERIES, sidecar), (path, record)):
        if target.is_file() and target.read_bytes() == data:
            continue
        with atomic_file(target) as handle:
            handle.write(data)


def _older(record: Mapping[str, Any]) -> str | None:
    """Why ``record`` is not of today's format (an older one), or None."""
    entry = record.get(SERIES_FILE) or {}
    inline = [key for key in SERIES_FIELDS if key in record]
    recorded = isinstance(entry, Mapping) and isinstance(entry.get("name"), str) and "sha256" in entry
    if recorded and entry.get("format") != SERIES_FORMAT:
        return f"a sidecar of format {entry.get('format', 1)}, not {SERIES_FORMAT} ({SERIES})"
    if inline:
        return f"an inline {inline[-1]!r} (an older format) instead of its sidecar {SERIES}"
    return None if recorded else f"no {SERIES_FILE!r} record of its sidecar {SERIES}"


def read_series(path: Path, record: Mapping[str, Any], read: Callable[[str], bytes] | None = None) -> dict[str, Any]:
    """The series that the result file ``path`` records (:data:`SERIES_FILE`), checked against its SHA-256 and
    decoded (:func:`decode_series`): ``history`` (a list) and, where the result has them, ``episodes``,
    ``curve`` and ``tracks`` (their numbers are checked by :mod:`experiments.result_files`).

    :param path: the result file (for the messages, and where the sidecar is read when ``read`` is None).
    :param record: the parsed ``result.json``.
    :param read: reads a file beside ``path`` by name (a Tune checkpoint on another filesystem); default: the
        local folder of ``path``.
    :raises ResultFileError: naming the sidecar (or ``path``, for a missing or malformed record).
    :raises OlderFormatError: for a record of an older format.
    """
    older = _older(record)
    if older is not None:
        raise OlderFormatError([(path, f"{older}; convert it with python -m experiments results-format PATH")])
    entry = record[SERIES_FILE]
    name = entry["name"]
    if Path(name).name != name or name in ("", ".", ".."):
        raise ResultFileError([(path, f"{SERIES_FILE}.name {name!r} is not a file name beside it")])
    sidecar = path.parent / name
    try:
        raw = read(name) if read is not None else sidecar.read_bytes()
    except FileNotFoundError as error:
        raise ResultFileError([(sidecar, f"missing (the series that {path.name} records)")]) from error
    except OSError as error:
        raise ResultFileError([(sidecar, f"unreadable ({error.strerror or error})")]) from error
    digest = hashlib.sha256(raw).hexdigest()
    if digest != entry["sha256"]:
        wanted = f"{entry['sha256']} that {path.name} records"
        raise ResultFileError([(sidecar, f"damaged or replaced: SHA-256 {digest}, not the {wanted}")])
    try:
        stored = json.loads(lzma.decompress(raw, format=lzma.FORMAT_XZ).decode())
    except (lzma.LZMAError, EOFError, UnicodeDecodeError, ValueError) as error:
        raise ResultFileError([(sidecar, f"not xz-compressed JSON ({error})")]) from error
    if not isinstance(stored, dict) or not isinstance(stored.get("history"), dict) or set(stored) - {*SERIES_FIELDS}:
        fields = ", ".join(repr(key) for key in SERIES_FIELDS if key != "history")
        raise ResultFileError([(sidecar, f"not an object of a 'history' and, optionally, {fields}")])
    try:
        return decode_series(stored)
    except ValueError as error:
        raise ResultFileError([(sidecar, f"not a sidecar of format {SERIES_FORMAT}: {error}")]) from error
