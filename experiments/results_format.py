"""Convert result files and sweep summaries of an older format into today's; the one place that knows them.

:func:`convert` takes ``result.json`` and ``summary.json`` files and folders (every one of both below them);
its command line is the ``results-format`` verb (:mod:`experiments.commands.results_format`). Running it
again changes nothing: a file already in today's format is left as it is, byte for byte. What it converts:

- **result files** (:mod:`experiments.result_store`): the series move to today's sidecar ``series.json.xz``
  (format 2: see :mod:`experiments.result_store` for its precision), from where they were: ``episodes``
  and ``curve`` inline in ``result.json`` until format 2, the training ``history`` and ``tracks`` inline
  before format 1 and in format 1's sidecar ``series.json.gz`` (gzip of JSON with sorted keys, its record
  ``{"name", "sha256"}`` without a ``format``), which is checked against its SHA-256 and then removed; a
  file without its whole scenario gets it, rebuilt from its ``env_kwargs`` over the
  defaults of the time before files recorded it (:data:`SCENARIO_BEFORE_RECORD`), and a recorded scenario
  without a field added since gets the value the field had when added (:data:`SCENARIO_FIELDS_ADDED`, else
  today's default, which by the project's rule reproduces the behaviour from before the field); a file
  without its resolved learner configuration gets its overrides over the zoo config of the commit it records
  (from this checkout's git history; today's where the history lacks it), and a zoo-config key added since
  takes the value the learner had before (:data:`ZOO_KEYS_ADDED`) unless the file set it; a spec
  without ``eval_seed_start`` was evaluated from env seed 100000; a file without ``checkpoint_every`` and
  ``resumed_at`` ran in one go. These are the values the readers reconstructed before they required the
  fields, except that a configuration is rebuilt over the zoo config of its own commit, not today's: the
  readers' guess from today's config was one the report did not trust (its commands named only the keys
  added since), and a key whose default changed since (HMCD's ``policy_kwargs``) was not the one trained.
- **summaries** (:func:`experiments.sweep_results.sweep_summary`): no machine-local path: the Tune
  experiment by name, the command lines' ``--storage`` / ``--results`` made portable
  (:func:`~experiments.sweep_results.portable_argv`), the skipped files' paths relative to the folder.

Each converted result file is checked (:func:`experiments.result_files.parse_result`) before it is written
(the sidecar first, then ``result.json``, each atomically).
"""

from __future__ import annotations

import gzip
import hashlib
import json
import subprocess
import tempfile
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path, PurePosixPath
from typing import Any

from experiments.evaluation import EVAL_SEED_BASE
from experiments.result_files import ResultFileError, parse_result
from experiments.result_store import (
    RESULT,
    SERIES,
    SERIES_FIELDS,
    SERIES_FILE,
    SERIES_FORMAT,
    read_series,
    result_bytes,
    write_result,
)
from experiments.sweep_results import portable_argv
from experiments.trial import TrialSpec, resolved_hyperparams, resolved_scenario
from experiments.zoo_config import zoo_hyperparams
from sb3_hmcd.common.model_files import atomic_file

ROOT = Path(__file__).resolve().parent.parent
SUMMARY = "summary.json"
#: Format 1's sidecar: the training history and tracks, gzip of JSON.
SERIES_V1 = "series.json.gz"
#: Scenario defaults that had changed by the time result files recorded their whole scenario, with the value
#: they had before: a file without a ``scenario`` was made under these, its ``env_kwargs`` on top.
SCENARIO_BEFORE_RECORD: dict[str, Any] = {"area_constraint": "penalty"}
#: Scenario fields added after files began to record their scenario whose default has changed since, with the
#: value they had when added: a recorded scenario without the field was made under that value.
SCENARIO_FIELDS_ADDED: dict[str, Any] = {"separation_constraint": "penalty"}
#: Zoo-config keys added after files began to record their resolved hyperparameters, by algorithm, with the
#: value the learner took before: a recorded configuration without the key was trained under it.
ZOO_KEYS_ADDED: dict[str, dict[str, Any]] = {"hmcd": {"velocity_transition_fraction": 1.0, "clip_target_q": False}}
#: The order of a result's fields as :func:`experiments.trial.run_trial` writes them (others follow).
ORDER = (
    "spec",
    "label",
    "scenario",
    "hyperparams",
    "episodes",
    "summary",
    "curve",
    "tracks",
    "history",
    "train_seconds",
    "total_seconds",
    "commit",
    "env_id",
    "checkpoint_every",
    "resumed_at",
)


def _scenario(data: Mapping[str, Any]) -> dict[str, Any]:
    scenario = data.get("scenario")
    if scenario is None:
        return resolved_scenario({**SCENARIO_BEFORE_RECORD, **SCENARIO_FIELDS_ADDED, **data["spec"]["env_kwargs"]})
    return {**resolved_scenario({}), **SCENARIO_FIELDS_ADDED, **scenario}


def zoo_config_then(algo: str, commit: str, root: Path = ROOT) -> str | None:
    """``zoo_configs/<algo>.yml`` as it was at ``commit`` (a file's ``commit``, ``+dirty`` or not), from the
    git history of ``root``; None where that history does not have it."""
    found = subprocess.run(
        ["git", "show", f"{commit.removesuffix('+dirty')}:zoo_configs/{algo}.yml"], cwd=root, capture_output=True
    )
    return found.stdout.decode() if found.returncode == 0 else None


def _trained_with(spec: Mapping[str, Any], commit: str) -> dict[str, Any]:
    """A learner's resolved configuration rebuilt from its overrides over the zoo config of the commit it was
    made at (:func:`zoo_config_then`; today's where that commit is unknown), as
    :func:`~experiments.trial.resolved_hyperparams` gives it."""
    trial = TrialSpec(**{**spec, "env_kwargs": {}})
    text = zoo_config_then(trial.algo, commit) if trial.trained else None
    if text is None:
        return resolved_hyperparams(trial)
    with tempfile.TemporaryDirectory(prefix="zoo-then-") as folder:
        (Path(folder) / f"{trial.algo}.yml").write_text(text)
        _, _, raw = zoo_hyperparams(trial.algo, trial.hyperparams, config_dir=Path(folder))
    return {key: value for key, value in json.loads(json.dumps(raw, default=str)).items() if key != "n_timesteps"}


def _hyperparams(data: Mapping[str, Any], spec: Mapping[str, Any]) -> dict[str, Any]:
    if "hyperparams" in data:
        trained, set_by_file = dict(data["hyperparams"]), data["hyperparams"].keys()
    else:
        trained = _trained_with(spec, str(data.get("commit", "unknown")))
        set_by_file = spec["hyperparams"].keys()
    if not trained:
        return trained
    earlier = ZOO_KEYS_ADDED.get(str(spec["algo"]), {})
    return {**trained, **{key: value for key, value in earlier.items() if key not in set_by_file}}


def convert_result(data: Mapping[str, Any], series: Mapping[str, Any]) -> dict[str, Any]:
    """A result in today's format (in memory, with its series) from a parsed result file of any format.

    :param data: the parsed ``result.json``.
    :param series: its series (inline, or from its sidecar of either format).
    """
    stored = {"eval_seed_start": EVAL_SEED_BASE, **data["spec"]}
    spec = {name: stored[name] for name in [*TrialSpec.__dataclass_fields__, *stored] if name in stored}
    whole = {
        **{key: value for key, value in data.items() if key != SERIES_FILE},
        **series,
        "spec": spec,
        "scenario": _scenario(data),
        "hyperparams": _hyperparams(data, spec),
        "checkpoint_every": data.get("checkpoint_every", 0),
        "resumed_at": data.get("resumed_at", []),
    }
    return {key: whole[key] for key in [*ORDER, *whole] if key in whole}


def _format_1_series(path: Path, record: Mapping[str, Any]) -> dict[str, Any]:
    """The history and tracks of a format-1 sidecar (:data:`SERIES_V1`), checked against the SHA-256 that
    ``record`` gives it."""
    entry = record[SERIES_FILE]
    sidecar = path.parent / str(entry["name"])
    try:
        raw = sidecar.read_bytes()
    except OSError as error:
        raise ResultFileError([(sidecar, f"unreadable ({error.strerror or error})")]) from error
    if hashlib.sha256(raw).hexdigest() != entry.get("sha256"):
        raise ResultFileError([(sidecar, f"damaged or replaced: not the SHA-256 that {path.name} records")])
    try:
        series = json.loads(gzip.decompress(raw).decode())
    except (OSError, EOFError, zlib.error, UnicodeDecodeError, ValueError) as error:
        raise ResultFileError([(sidecar, f"not gzip-compressed JSON ({error})")]) from error
    if not isinstance(series, dict):
        raise ResultFileError([(sidecar, "not an object of a 'history' and, optionally, 'tracks'")])
    return series


def _series(path: Path, data: Mapping[str, Any]) -> dict[str, Any]:
    """A result file's series wherever its format keeps them: inline, in a format-1 or today's sidecar."""
    inline = {key: data[key] for key in SERIES_FIELDS if key in data}
    entry = data.get(SERIES_FILE)
    if not isinstance(entry, Mapping):
        return inline
    if entry.get("format") == SERIES_FORMAT:
        return read_series(path, data)
    return {**inline, **_format_1_series(path, data)}


def convert_result_file(path: Path) -> bool:
    """Rewrite one ``result.json`` (and its sidecar) in today's format; return whether a byte changed.

    :raises ResultFileError: naming the file when it is not a result file, or its conversion fails the checks.
    """
    try:
        data = json.loads(path.read_bytes())
    except (OSError, ValueError) as error:
        raise ResultFileError([(path, f"not a readable JSON result file ({error})")]) from error
    if not isinstance(data, dict) or not isinstance(data.get("spec"), dict):
        raise ResultFileError([(path, "not a result file (no 'spec' object)")])
    converted = convert_result(data, _series(path, data))
    record, sidecar = result_bytes(converted)
    parse_result(record, path, lambda name: sidecar if name == SERIES else (path.parent / name).read_bytes())
    before = [target.read_bytes() if target.is_file() else None for target in (path, path.parent / SERIES)]
    earlier = path.parent / SERIES_V1
    if before == [record, sidecar] and not earlier.is_file():
        return False
    write_result(path, converted)
    earlier.unlink(missing_ok=True)  # format 1's sidecar, now in today's
    return True


def _portable_path(value: str, folder: Path) -> str:
    """A skipped file's path relative to its summary's folder (an absolute one from elsewhere: its last
    three parts, ``<label>/seed_<s>/result.json``)."""
    path = Path(value)
    if not path.is_absolute():
        return value
    return str(path.relative_to(folder)) if path.is_relative_to(folder) else str(Path(*path.parts[-3:]))


def convert_summary(data: Mapping[str, Any], folder: Path) -> dict[str, Any]:
    """A sweep summary without machine-local paths (see the module docstring).

    :param data: the parsed ``summary.json``.
    :param folder: its folder (the experiment's results folder).
    """

    def command(settings: Any) -> Any:
        if isinstance(settings, Mapping) and isinstance(settings.get("argv"), list):
            return {**settings, "argv": portable_argv(settings["argv"])}
        return settings

    converted = dict(data)
    if isinstance(data.get("tune_experiment"), str):
        converted["tune_experiment"] = PurePosixPath(data["tune_experiment"].rstrip("/")).name
    if "settings" in data:
        converted["settings"] = command(data["settings"])
    if isinstance(data.get("commands"), list):
        converted["commands"] = [command(settings) for settings in data["commands"]]
    if isinstance(data.get("skipped_result_files"), list):
        converted["skipped_result_files"] = [
            {**item, "path": _portable_path(str(item["path"]), folder.resolve())} if isinstance(item, dict) else item
            for item in data["skipped_result_files"]
        ]
    return converted


def convert_summary_file(path: Path) -> bool:
    """Rewrite one ``summary.json`` without machine-local paths; return whether a byte changed."""
    raw = path.read_bytes()
    data = json.loads(raw)
    if not isinstance(data, dict):
        raise ResultFileError([(path, "not a sweep summary (a JSON object)")])
    converted = json.dumps(convert_summary(data, path.parent), separators=(",", ":"), default=str).encode()
    if json.loads(converted) == data:
        return False
    with atomic_file(path) as handle:
        handle.write(converted)
    return True


def files(paths: Iterable[Path]) -> list[Path]:
    """The result files and summaries of ``paths`` (files as given, folders searched), in order, once each.

    :raises ResultFileError: for a path that is neither a folder nor a ``result.json`` / ``summary.json``.
    """
    found: list[Path] = []
    for path in paths:
        if path.is_dir():
            found += sorted(p for p in path.rglob("*.json") if p.name in (RESULT, SUMMARY))
        elif path.name in (RESULT, SUMMARY) and path.is_file():
            found.append(path)
        else:
            raise ResultFileError([(path, f"neither a folder nor a {RESULT} or {SUMMARY}")])
    return list(dict.fromkeys(found))


def convert(paths: Iterable[Path]) -> list[Path]:
    """Convert every result file and summary of ``paths`` (:func:`files`); return those that changed.

    :raises ResultFileError: listing every file that could not be converted (the others are converted).
    """
    changed, problems = [], []
    for path in files(paths):
        try:
            if (convert_summary_file if path.name == SUMMARY else convert_result_file)(path):
                changed.append(path)
        except ResultFileError as error:
            problems += error.problems
    if problems:
        raise ResultFileError(problems)
    return changed
