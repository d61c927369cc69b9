"""How one trial's result is kept on disk: ``result.json`` and its series beside it.

A result (what :func:`experiments.trial.run_trial` returns) holds two long series, most of its size: the
per-episode training ``history`` and the ``tracks`` of its first evaluation episode (positions per slot). On
disk they are a sidecar, :data:`SERIES` (``series.json.gz``) in the same folder, and ``result.json``
records it by name and SHA-256 of its bytes::

    "series_file": {"name": "series.json.gz", "sha256": "<64 hex digits>"}

The sidecar is gzip (mtime 0) of compact JSON with sorted keys (``{"history": [...], "tracks": {...}}``,
``tracks`` only where the result has them), so the same series always give the same bytes.
:func:`write_result` writes both through :func:`sb3_hmcd.common.model_files.atomic_file`, the sidecar first
and ``result.json`` last, so a killed process never leaves a ``result.json`` whose sidecar is missing;
:func:`read_series` is the one loader of a sidecar, and every reader gets the history and the tracks
through it (:func:`experiments.result_files.read_result` puts them back into the result).
"""

from __future__ import annotations

import gzip
import hashlib
import json
import zlib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_hmcd.common.model_files import atomic_file

#: A result file's name, and that of its sidecar.
RESULT = "result.json"
SERIES = "series.json.gz"
#: The field of ``result.json`` that records the sidecar, and the fields of a result kept in it.
SERIES_FILE = "series_file"
SERIES_FIELDS = ("tracks", "history")


class ResultFileError(ValueError):
    """One or more result files that cannot be used; the message names each file and what is wrong.

    :ivar problems: ``(path, problem)`` pairs, one per file at fault (a problem between two files names
        the other one in its text).
    """

    def __init__(self, problems: Sequence[tuple[Path, str]]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(f"{path}: {problem}" for path, problem in self.problems))


class OlderFormatError(ResultFileError):
    """A result file of an older format (an inline history, a field not recorded yet):
    ``python -m experiments results-format`` converts it (:mod:`experiments.results_format`)."""


def series_bytes(series: Mapping[str, Any]) -> bytes:
    """The sidecar's bytes for ``series``: the same series always give the same bytes.

    :param series: the result's :data:`SERIES_FIELDS` (``history``, and ``tracks`` where it has them).
    """
    text = json.dumps(dict(series), sort_keys=True, separators=(",", ":"), default=str)
    return gzip.compress(text.encode(), compresslevel=9, mtime=0)


def result_bytes(result: Mapping[str, Any]) -> tuple[bytes, bytes]:
    """``(result.json, sidecar)`` bytes of a result holding its series: the :data:`SERIES_FIELDS` go to the
    sidecar and its record takes the place of the first of them among the fields (an earlier record is
    replaced).

    :param result: a result with a ``history`` list (and ``tracks``, optional).
    """
    sidecar = series_bytes({key: result[key] for key in SERIES_FIELDS if key in result})
    entry = {"name": SERIES, "sha256": hashlib.sha256(sidecar).hexdigest()}
    record: dict[str, Any] = {}
    for key, value in result.items():
        if key in SERIES_FIELDS:
            record.setdefault(SERIES_FILE, entry)
        elif key != SERIES_FILE:
            record[key] = value
    # compact: result files are committed
    return json.dumps(record, separators=(",", ":"), default=str).encode(), sidecar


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


def read_series(path: Path, record: Mapping[str, Any], read: Callable[[str], bytes] | None = None) -> dict[str, Any]:
    """The series that the result file ``path`` records (:data:`SERIES_FILE`), checked against its SHA-256 and
    parsed: ``history`` (a list) and, where the result has them, ``tracks`` (their numbers are checked by
    :mod:`experiments.result_files`).

    :param path: the result file (for the messages, and where the sidecar is read when ``read`` is None).
    :param record: the parsed ``result.json``.
    :param read: reads a file beside ``path`` by name (a Tune checkpoint on another filesystem); default: the
        local folder of ``path``.
    :raises ResultFileError: naming the sidecar (or ``path``, for a missing or malformed record).
    """
    entry = record.get(SERIES_FILE)
    inline = [key for key in SERIES_FIELDS if key in record]
    if inline or not isinstance(entry, Mapping) or not isinstance(entry.get("name"), str) or "sha256" not in entry:
        found = f"an inline {inline[-1]!r} (an older format)" if inline else f"no {SERIES_FILE!r} record"
        hint = "convert it with python -m experiments results-format PATH"
        raise OlderFormatError([(path, f"{found} instead of its sidecar {SERIES}; {hint}")])
    name = entry["name"]
    if Path(name).name != name or name in ("", ".", ".."):
        raise ResultFileError([(path, f"{SERIES_FILE}.name {name!r} is not a file name beside it")])
    sidecar = path.parent / name
    try:
        raw = read(name) if read is not None else sidecar.read_bytes()
    except FileNotFoundError as error:
        raise ResultFileError([(sidecar, f"missing (the history and tracks that {path.name} records)")]) from error
    except OSError as error:
        raise ResultFileError([(sidecar, f"unreadable ({error.strerror or error})")]) from error
    digest = hashlib.sha256(raw).hexdigest()
    if digest != entry["sha256"]:
        wanted = f"{entry['sha256']} that {path.name} records"
        raise ResultFileError([(sidecar, f"damaged or replaced: SHA-256 {digest}, not the {wanted}")])
    try:
        series = json.loads(gzip.decompress(raw).decode())
    except (OSError, EOFError, zlib.error, UnicodeDecodeError, ValueError) as error:
        raise ResultFileError([(sidecar, f"not gzip-compressed JSON ({error})")]) from error
    if not isinstance(series, dict) or not isinstance(series.get("history"), list) or set(series) - {*SERIES_FIELDS}:
        raise ResultFileError([(sidecar, "not an object of a 'history' list and, optionally, 'tracks'")])
    return series
