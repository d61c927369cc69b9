"""Result files read with checks: a damaged, foreign or inconsistent ``result.json`` is named, never trusted.

Every reader of the sweep's result files (the report, the sweep's resume check and its summary) goes through
this module:

- :func:`read_result` reads one file and its series (evaluation episodes, curve, training history and
  tracks: the sidecar ``series.json.xz`` beside it, :mod:`experiments.result_store`) and checks them on
  their own: readable UTF-8 JSON, an object
  with a valid and whole ``spec`` (every :class:`~experiments.trial.TrialSpec` field), its ``label``, the
  whole scenario (every :class:`~star_ris_uvaa.ScenarioConfig` field) and resolved ``hyperparams`` it was
  made with (:data:`REQUIRED`), at least one evaluation episode with every metric of
  :data:`experiments.stats.METRICS`, a sidecar whose SHA-256 is the recorded one, a training history where
  the trial trained for at least one episode, and only finite real numbers in ``episodes``, ``summary``,
  ``curve``, ``history``, ``tracks`` and the timings. It raises :class:`ResultFileError` naming the file
  (or the sidecar), and the field where there is one (``episodes[3].episode_reward is nan``). A file in an
  older format (an inline history, an earlier sidecar, a scenario without a field added since) is refused
  with the command that converts it (:mod:`experiments.results_format`).
- :func:`folder_problems` checks the files of one experiment folder against each other and against the
  folder: each file at ``<label>/seed_<seed>/`` of its own spec, a label the experiment can make
  (:func:`expected_label`) on the experiment's fixed scenario fields, no seed of a configuration twice,
  and one scenario, learner configuration, budget and evaluation per configuration (both files named).
- :func:`load_experiment` and :func:`load_experiments` read whole folders: ``strict`` raises one
  :class:`ResultFileError` listing every problem; otherwise each offending file is left out with a
  warning and the problems are returned with the files that passed.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.algorithms import UNTRAINED
from experiments.result_store import RESULT as RESULT  # re-exported: the readers' names for them
from experiments.result_store import SERIES_FIELDS, SERIES_FILE, read_series
from experiments.result_store import OlderFormatError as OlderFormatError
from experiments.result_store import ResultFileError as ResultFileError
from experiments.stats import METRICS
from experiments.sweep_specs import EXPERIMENTS, HYPERPARAMETER_KEYS
from experiments.trial import TrialSpec, recorded_hyperparams, recorded_scenario, resolved_scenario

#: Where a folder's result files are found.
PATTERN = f"*/seed_*/{RESULT}"
#: Parts of a file whose numbers feed tables and figures: every number in them must be finite.
NUMERIC_LISTS = ("episodes", "curve", "history")
NUMERIC_SCALARS = ("train_seconds", "total_seconds")
#: Fields every result file records (besides ``spec``, ``label``, ``episodes``, ``summary`` and ``curve``),
#: with their JSON type; ``tracks`` is optional.
REQUIRED = {
    "scenario": dict,
    "hyperparams": dict,
    "commit": str,
    "checkpoint_every": int,
    "resumed_at": list,
}
#: ``read(name)``: the bytes of the file ``name`` beside a result file.
Reader = Callable[[str], bytes]
#: How an error about an older file's format ends.
CONVERT = "an older format? convert it with python -m experiments results-format PATH"


class _Invalid(Exception):
    """A problem of the file being checked (the caller adds the path)."""


class _OlderFormat(_Invalid):
    """A field that files of an older format lack (:class:`~experiments.result_store.OlderFormatError`)."""


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _Invalid(f"{where} is {value!r} ({type(value).__name__}), not a number")
    if not math.isfinite(value):
        raise _Invalid(f"{where} is {value!r}, not a finite number")
    return float(value)


def _rows(data: Mapping[str, Any], key: str) -> list[Mapping[str, Any]]:
    """``data[key]``: a list of objects whose values are all finite numbers."""
    rows = data.get(key)
    if not isinstance(rows, list):
        raise _Invalid(f"{key} is {type(rows).__name__}, not a list")
    for index, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise _Invalid(f"{key}[{index}] is {type(row).__name__}, not an object")
        for field, value in row.items():
            _number(value, f"{key}[{index}].{field}")
    return rows


def _spec(data: Mapping[str, Any]) -> TrialSpec:
    stored = data.get("spec")
    if not isinstance(stored, Mapping):
        raise _Invalid("no 'spec' object (the trial it was made by)" if stored is None else "'spec' is not an object")
    for key, kind in (("algo", str), ("seed", int), ("timesteps", int), ("env_kwargs", Mapping)):
        if not isinstance(stored.get(key), kind) or isinstance(stored.get(key), bool):
            raise _Invalid(f"spec.{key} is {stored.get(key)!r}, not a {kind.__name__}")
    missing = [name for name in TrialSpec.__dataclass_fields__ if name not in stored]
    if missing:
        raise _OlderFormat(f"spec has no {', '.join(missing)} ({CONVERT})")
    try:
        fields: dict[str, Any] = {key: dict(v) if isinstance(v, Mapping) else v for key, v in stored.items()}
        spec = TrialSpec(**fields)
    except (TypeError, ValueError) as error:
        raise _Invalid(f"spec is not a trial spec ({error})") from error
    if spec.seed < 0:
        raise _Invalid(f"spec.seed is {spec.seed}, not >= 0")
    if data.get("label") != spec.label:
        raise _Invalid(f"label {data.get('label')!r} is not its spec's label {spec.label!r}")
    return spec


def _recorded(data: Mapping[str, Any]) -> None:
    """The fields of :data:`REQUIRED`, and a whole scenario: every :class:`~star_ris_uvaa.ScenarioConfig` field."""
    for key, kind in REQUIRED.items():
        value = data.get(key)
        if value is None:
            raise _OlderFormat(f"no {key!r} ({CONVERT})")
        if not isinstance(value, kind) or isinstance(value, bool):
            raise _Invalid(f"{key} is {type(value).__name__}, not a {kind.__name__}")
    fields = resolved_scenario({}).keys()
    missing, unknown = sorted(fields - data["scenario"].keys()), sorted(data["scenario"].keys() - fields)
    if missing:
        raise _OlderFormat(f"scenario has no {', '.join(missing)} ({CONVERT})")
    if unknown:
        raise _Invalid(f"scenario has {', '.join(unknown)}, which no ScenarioConfig field is")


def _tracks(data: Mapping[str, Any]) -> None:
    tracks = data.get("tracks")
    if tracks is None:
        return
    if not isinstance(tracks, Mapping):
        raise _Invalid("tracks is not an object")
    for key in ("uav_positions", "user_positions"):
        if key not in tracks:
            continue
        try:
            values = np.asarray(tracks[key], dtype=float)
        except (TypeError, ValueError) as error:
            raise _Invalid(f"tracks.{key} is not an array of numbers ({error})") from error
        if values.ndim != 3 or not np.isfinite(values).all():
            raise _Invalid(f"tracks.{key} must be a finite (slots + 1, N, d) array, got shape {values.shape}")


def _check_result(data: Any) -> TrialSpec:
    """Check one parsed result file on its own, its sidecar aside (see the module docstring); return its spec.

    :param data: the parsed JSON.
    :raises _Invalid: with the problem (:func:`read_result` adds the path).
    """
    if not isinstance(data, Mapping):
        raise _Invalid(f"a JSON {type(data).__name__}, not an object")
    spec = _spec(data)
    _recorded(data)
    summary = data.get("summary")
    if not isinstance(summary, Mapping):
        raise _Invalid("no 'summary' object")
    for key, value in summary.items():
        _number(value, f"summary.{key}")
    for key in NUMERIC_SCALARS:
        if key in data:
            _number(data[key], key)
    return spec


def _episodes(series: Mapping[str, Any]) -> None:
    """The evaluation episodes (at least one, each with every metric) and the curve: rows of finite numbers."""
    episodes = _rows(series, "episodes")
    if not episodes:
        raise _Invalid("no evaluation episodes")
    for index, row in enumerate(episodes):
        missing = [key for key in ("seed", *METRICS) if key not in row]
        if missing:
            raise _Invalid(f"episodes[{index}] has no {', '.join(missing)}")
    _rows(series, "curve")


def _with_series(path: Path, data: dict[str, Any], spec: TrialSpec, read: Reader | None) -> dict[str, Any]:
    """``data`` with the checked series of its sidecar (:func:`~experiments.result_store.read_series`) in
    place of its record."""
    series = read_series(path, data, read)
    sidecar = path.parent / data[SERIES_FILE]["name"]
    try:
        _episodes(series)
        _rows(series, "history")
        _tracks(series)
    except _Invalid as problem:
        raise ResultFileError([(sidecar, str(problem))]) from problem
    horizon = int(recorded_scenario(data)["horizon"])
    if not series["history"] and spec.algo not in UNTRAINED and spec.timesteps >= horizon:
        empty = f"empty history in {sidecar.name}: a learner trained for {spec.timesteps} slots has training episodes"
        raise ResultFileError([(path, empty)])
    result: dict[str, Any] = {}
    for key, value in data.items():
        if key == SERIES_FILE:
            result.update({field: series[field] for field in SERIES_FIELDS if field in series})
        result[key] = value
    return result


def parse_result(raw: bytes, path: Path, read: Reader | None = None) -> dict[str, Any]:
    """Parse the bytes of one result file and check it on its own (:func:`_check_result`), with its series
    read from its sidecar and checked (:func:`~experiments.result_store.read_series`).

    :param raw: the file's content.
    :param path: where it was read (for the message, and the folder of its sidecar).
    :param read: reads a file beside ``path`` by name (default: from the local folder of ``path``).
    :raises ResultFileError: naming ``path`` (or the sidecar) and what is wrong.
    """
    try:
        if not raw.strip():
            raise _Invalid("empty file")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as error:
            raise _Invalid(f"not UTF-8 text (binary or damaged at byte {error.start})") from error
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            # a string cut short is reported where it starts, anything else where the text stops
            ends_early = error.pos >= len(text.rstrip()) - 1 or error.msg.startswith("Unterminated string")
            cut = " (truncated?)" if ends_early else ""
            raise _Invalid(f"not valid JSON: {error.msg} at line {error.lineno}, column {error.colno}{cut}") from error
        spec = _check_result(data)
    except _Invalid as problem:
        kind = OlderFormatError if isinstance(problem, _OlderFormat) else ResultFileError
        raise kind([(path, str(problem))]) from problem
    return _with_series(path, dict(data), spec, read)


def read_result(path: Path) -> dict[str, Any]:
    """Read one result file and its sidecar, and check them (:func:`parse_result`).

    :raises ResultFileError: naming the file and what is wrong with it (unreadable included).
    """
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise ResultFileError([(path, f"unreadable ({error.strerror or error})")]) from error
    return parse_result(raw, path)


def expected_label(experiment: str, spec: TrialSpec) -> str | None:
    """The label ``experiment``'s registry gives a trial of ``spec``'s algorithm and swept value, or None
    when the experiment has no configuration like it (a variant label it does not know, another algorithm).

    :param experiment: an :data:`~experiments.sweep_specs.EXPERIMENTS` key.
    """
    registry = EXPERIMENTS[experiment]
    if registry.variants:
        variant = registry.variants.get(spec.label)
        return spec.label if variant is not None and variant[0] == spec.algo else None
    if registry.key is None or (registry.key in HYPERPARAMETER_KEYS and spec.algo in UNTRAINED):
        return spec.algo
    value = registry.value_of(spec)
    return None if value is None else f"{spec.algo}_{registry.symbol}={value:g}"


def _differences(a: Mapping[str, Any], b: Mapping[str, Any]) -> str:
    keys = sorted(set(a) | set(b))
    return ", ".join(f"{key} {a.get(key)!r} vs {b.get(key)!r}" for key in keys if a.get(key) != b.get(key))


def _setup(result: Mapping[str, Any]) -> dict[str, Mapping[str, Any]]:
    """What the seeds of one configuration must share within an evaluation set: scenario, learner
    configuration, budget, evaluation."""
    spec = result["spec"]
    return {
        "scenario": recorded_scenario(result),
        "hyperparameters": recorded_hyperparams(result),
        "budget and evaluation": {key: spec.get(key) for key in ("algo", "timesteps", "eval_episodes")},
    }


def _placement(experiment: str | None, path: Path, spec: TrialSpec, result: Mapping[str, Any]) -> str | None:
    """Why the file at ``path`` does not belong there, or None."""
    if path.parent.name != f"seed_{spec.seed}" or path.parent.parent.name != spec.label:
        return f"a result of {spec.label}/seed_{spec.seed} filed under {path.parent.parent.name}/{path.parent.name}"
    if experiment not in EXPERIMENTS:
        return None
    wanted = expected_label(experiment, spec)
    if wanted != spec.label:
        return f"label {spec.label!r} is foreign to {experiment} (its {spec.algo} trials are labelled {wanted!r})"
    fixed = resolved_scenario(EXPERIMENTS[experiment].env_kwargs)
    scenario = recorded_scenario(result)
    wrong = {key: scenario[key] for key in EXPERIMENTS[experiment].env_kwargs if scenario[key] != fixed[key]}
    if wrong:
        return f"{experiment} fixes {_differences(fixed, {**fixed, **wrong})}"
    return None


def folder_problems(experiment: str | None, files: Sequence[tuple[Path, Mapping[str, Any]]]) -> list[tuple[Path, str]]:
    """The problems between the (individually valid) files of one experiment folder.

    :param experiment: the folder's experiment (an :data:`EXPERIMENTS` key; another name checks placement,
        duplicates and consistency only).
    :param files: ``(path, parsed result)`` in a fixed order (sorted paths): the first of two files that
        disagree is the reference, the second is named at fault. The seeds of a label evaluated on other
        episodes (``eval_seed_start``: tuning or held-out, docs/statistics.md) form a configuration of their own.
    :return: ``(path at fault, problem)``.
    """
    problems: list[tuple[Path, str]] = []
    seen: dict[tuple[str, int], Path] = {}
    first_of: dict[tuple[str, int], tuple[Path, dict[str, Mapping[str, Any]]]] = {}
    for path, result in files:
        spec = TrialSpec(**result["spec"])
        key = (spec.label, spec.seed)
        if key in seen:
            problems.append((path, f"duplicate of {seen[key]} ({spec.label}, seed {spec.seed})"))
            continue
        seen[key] = path
        placed = _placement(experiment, path, spec, result)
        if placed is not None:
            problems.append((path, placed))
            continue
        setup = _setup(result)
        group = (spec.label, spec.eval_seed_start)  # the tuning and held-out runs of a label may differ
        if group not in first_of:
            first_of[group] = (path, setup)
            continue
        reference, wanted = first_of[group]
        for what, value in setup.items():
            if value != wanted[what]:
                problems.append((path, f"{what} differs from {reference}: {_differences(value, wanted[what])}"))
                break
    return problems


def warn(problems: Iterable[tuple[Path, str]], action: str = "left out") -> None:
    """Print one warning line per problem on stderr."""
    for path, problem in problems:
        print(f"warning: {path}: {problem}; {action}", file=sys.stderr)


@dataclass
class Loaded:
    """The result files of a folder that passed (``(path, result)``), and the problems of those left out."""

    files: list[tuple[Path, dict[str, Any]]]
    problems: list[tuple[Path, str]]

    @property
    def results(self) -> list[dict[str, Any]]:
        """The results that passed, in path order."""
        return [result for _, result in self.files]


def load_experiment(folder: Path, experiment: str | None = None, strict: bool = True) -> Loaded:
    """Every result file of one experiment folder (``<folder>/<label>/seed_<s>/result.json``), checked.

    :param folder: the experiment's folder.
    :param experiment: its :data:`EXPERIMENTS` key (default: the folder's name).
    :param strict: raise for any problem; otherwise leave out each offending file with a warning.
    :raises ResultFileError: (``strict``) listing every problem of the folder.
    """
    experiment = folder.name if experiment is None else experiment
    problems: list[tuple[Path, str]] = []
    valid: list[tuple[Path, dict[str, Any]]] = []
    for path in sorted(folder.glob(PATTERN)):
        try:
            valid.append((path, read_result(path)))
        except ResultFileError as error:
            problems += error.problems
    between = folder_problems(experiment, valid)
    problems += between
    if strict and problems:
        raise ResultFileError(problems)
    warn(problems)
    at_fault = {path for path, _ in between}
    return Loaded([(path, result) for path, result in valid if path not in at_fault], problems)


def load_experiments(root: Path, names: Iterable[str], strict: bool = True) -> dict[str, list[dict[str, Any]]]:
    """:func:`load_experiment` of each ``root / name`` that has result files (name -> results).

    :raises ResultFileError: (``strict``) listing every problem of every folder.
    """
    found: dict[str, list[dict[str, Any]]] = {}
    problems: list[tuple[Path, str]] = []
    for name in names:
        try:
            loaded = load_experiment(root / name, name, strict=strict)
        except ResultFileError as error:
            problems += error.problems
            continue
        if loaded.results:
            found[name] = loaded.results
    if problems:
        raise ResultFileError(problems)
    return found
