"""The sweep's result folder: where each trial's file goes, which files are of other trials, the summary.

``<results>/<experiment>/<label>/seed_<s>/result.json`` per trial (:func:`result_path`); a file there of
another trial (other scenario or hyperparameters under the same label) is never replaced silently
(:func:`other_trials`, :func:`other_trials_error`); ``<results>/<experiment>/summary.json`` is
:func:`sweep_summary`'s (:func:`write_summary` writes and prints it). Every file is
read through :mod:`experiments.result_files`: a damaged one at a trial's path counts as not there (the trial
runs again and replaces it, with a warning), and the summary's statistics leave out each file that fails its
checks, listing it under ``skipped_result_files``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from experiments.provenance import git_commit, write_json_atomically
from experiments.result_files import RESULT, OlderFormatError, ResultFileError, load_experiment, read_result, warn
from experiments.trial import TrialSpec, same_trial

#: Options of ``python -m experiments sweep`` that say where and how a sweep runs, not which trials it runs;
#: two commands that differ only in these (say, rerun on another machine) are one command in the summary.
EXECUTION_OPTIONS = frozenset({"--workers", "--address", "--storage", "--results", "--max-failures", "--wandb-project"})
#: The same for the flags without a value.
EXECUTION_FLAGS = frozenset({"--replace", "--no-reuse"})
#: Options whose value is a path on the machine the command ran on (:func:`portable_argv`).
PATH_OPTIONS = frozenset({"--storage", "--results"})
ROOT = Path(__file__).resolve().parent.parent


def portable(value: str, root: Path = ROOT) -> str | None:
    """A path value as a summary records it: a URI or relative path as given, an absolute path under ``root``
    relative to it, any other absolute path None (it names a place on one machine only)."""
    if "://" in value or not Path(value).is_absolute():
        return value
    try:
        return str(Path(value).relative_to(root))
    except ValueError:
        return None


def portable_argv(argv: Sequence[str], root: Path = ROOT) -> list[str]:
    """``argv`` with its :data:`PATH_OPTIONS` values :func:`portable`: an option whose value is a path outside
    the repository is left out with its value (where a sweep ran does not decide its trials)."""
    kept: list[str] = []
    words = iter(argv)
    for word in words:
        option, equals, inline = word.partition("=")
        if option not in PATH_OPTIONS:
            kept.append(word)
            continue
        value = portable(inline if equals else next(words, ""), root)
        if value is not None:
            kept += [f"{option}={value}"] if equals else [option, value]
    return kept


def result_path(results: Path, experiment: str, spec: TrialSpec) -> Path:
    """Where the sweep writes a trial's result file."""
    return results / experiment / spec.label / f"seed_{spec.seed}" / RESULT


def stored_result(path: Path) -> dict[str, Any] | None:
    """The checked result file at ``path``; None when there is none, or when it is damaged (with a warning:
    the trial counts as not run, and its new result replaces the file).

    :raises SystemExit: for a file of an older format, which is converted, never trained over.
    """
    if not path.is_file():
        return None
    try:
        return read_result(path)
    except OlderFormatError as error:
        hint = f"convert the folder first: python -m experiments results-format {path.parents[2]}"
        raise SystemExit(f"{error}\n{hint}") from error
    except ResultFileError as error:
        warn(error.problems, "the trial counts as not run and its new result will replace the file")
        return None


def scan_trials(results: Path, experiment: str, specs: Sequence[TrialSpec]) -> tuple[list[TrialSpec], list[Path]]:
    """Each spec's result file, read once: the specs still to run (no valid file of exactly that spec), and
    the valid files at the specs' paths that are of other trials (say, made with other ``--env`` or
    ``--param`` overrides, which do not enter the label, or before a default changed)."""
    todo, others = [], []
    for spec in specs:
        path = result_path(results, experiment, spec)
        result = stored_result(path)
        if result is None or not same_trial(result, spec):
            todo.append(spec)
            if result is not None:
                others.append(path)
    return todo, others


def finished(results: Path, experiment: str, spec: TrialSpec) -> bool:
    """Whether a valid result file of exactly this spec is already in the results tree."""
    return not scan_trials(results, experiment, [spec])[0]


def other_trials(results: Path, experiment: str, specs: Sequence[TrialSpec]) -> list[Path]:
    """The valid result files at the specs' paths that are of other trials (:func:`scan_trials`)."""
    return scan_trials(results, experiment, specs)[1]


def other_trials_error(others: Sequence[Path]) -> SystemExit:
    """What stops a sweep that found result files of other trials at its paths (:func:`scan_trials`), the first
    five listed."""
    listed = "\n  ".join(str(path) for path in others[:5]) + ("\n  ..." if len(others) > 5 else "")
    return SystemExit(
        f"{len(others)} result file(s) at this sweep's paths are of other trials (another scenario or other "
        f"hyperparameters under the same label):\n  {listed}\nkeep them with --name <folder> or --results "
        "<root>, or retrain and replace them with --replace"
    )


def _is_result_of(result: Mapping[str, Any] | None, spec: TrialSpec) -> bool:
    return result is not None and same_trial(result, spec)


def _reused(result: Mapping[str, Any] | None) -> dict[str, Any]:
    """``{"reused_from": ...}`` for a result file copied from another experiment's folder
    (:mod:`experiments.sweep_reuse`), else ``{}``."""
    origin = None if result is None else result.get("reused_from")
    return {} if origin is None else {"reused_from": origin}


def command_key(settings: Mapping[str, Any]) -> str:
    """``settings`` (a summary's command) with the :data:`EXECUTION_OPTIONS` and their values and the
    :data:`EXECUTION_FLAGS` left out of its ``argv``: what decides the trials a command runs. Settings without
    an ``argv`` are their own key."""
    if not isinstance(settings.get("argv"), list):
        return json.dumps(settings, sort_keys=True)
    words = iter(settings["argv"])
    kept: list[str] = []
    for word in words:
        if word in EXECUTION_OPTIONS:
            next(words, None)  # each takes one value
        elif word not in EXECUTION_FLAGS and word.split("=", 1)[0] not in EXECUTION_OPTIONS:
            kept.append(word)
    return json.dumps({**settings, "argv": kept}, sort_keys=True)


def sweep_summary(
    results: Path,
    experiment: str,
    specs: Sequence[TrialSpec],
    tune_experiment: str | None,
    settings: Mapping[str, Any] | None,
) -> dict[str, Any]:
    """The summary of one sweep command: its settings and trial states, and the statistics of the folder.

    Nothing in it names a place on one machine: ``tune_experiment`` is the Tune experiment's name (not its
    storage path; None for trials run in-process), the command line's paths are :func:`portable_argv`, the
    skipped files' paths are relative to the folder.

    ``trials`` are this command's; ``statistics`` (:func:`experiments.stats.summarise_results`) cover every
    result file under ``<results>/<experiment>/``, so that the summary written by the last of several
    commands (say, the learners and then the references) describes all of them, as the report does.
    ``commands`` lists the settings of each command that wrote the summary, oldest first; a command that
    differs from an earlier one only in where and how it ran (:func:`command_key`) replaces it.
    """
    from experiments.stats import summarise_results

    folder = results / experiment
    commands = []
    if (folder / "summary.json").is_file():
        try:
            commands = list(json.loads((folder / "summary.json").read_text()).get("commands", []))
        except (OSError, ValueError, AttributeError, TypeError):
            print(f"warning: {folder / 'summary.json'} is unreadable; its list of commands starts again")
    settings = dict(settings or {})
    if isinstance(settings.get("argv"), list):
        settings["argv"] = portable_argv(settings["argv"])
    key = command_key(settings)
    commands = [command for command in commands if command_key(command) != key] + [settings]
    loaded = load_experiment(folder, experiment, strict=False)
    valid = dict(loaded.files)
    found = {id(spec): result_path(results, experiment, spec) for spec in specs}
    return {
        "experiment": experiment,
        "tune_experiment": tune_experiment,
        "settings": settings,
        "commands": commands,
        "commit": git_commit(),
        "trials": [
            {
                "run_name": spec.run_name,
                "label": spec.label,
                "seed": spec.seed,
                "result": str(found[id(spec)].relative_to(folder)),
                "status": "finished" if _is_result_of(valid.get(found[id(spec)]), spec) else "missing",
                **_reused(valid.get(found[id(spec)])),
            }
            for spec in specs
        ],
        "result_files": len(loaded.results),
        "skipped_result_files": [
            {"path": str(path.relative_to(folder)) if path.is_relative_to(folder) else path.name, "problem": problem}
            for path, problem in loaded.problems
        ],
        "statistics": summarise_results(experiment, loaded.results),
    }


def write_summary(
    results: Path,
    experiment: str,
    specs: Sequence[TrialSpec],
    tune_experiment: str | None,
    settings: Mapping[str, Any] | None,
    failed: Sequence[str],
    start: float,
) -> dict[str, Any]:
    """Write and print the sweep's summary (:func:`sweep_summary`, its wall time since
    ``start``, and the status ``failed`` for a missing trial Tune gave up on); return it."""
    summary = sweep_summary(results, experiment, specs, tune_experiment, settings)
    summary["wall_seconds"] = time.perf_counter() - start
    for trial in summary["trials"]:
        if trial["status"] == "missing" and trial["run_name"] in failed:
            trial["status"] = "failed"
    unfinished = [t["run_name"] for t in summary["trials"] if t["status"] != "finished"]
    write_json_atomically(results / experiment / "summary.json", summary)
    print(
        f"{experiment}: {len(specs) - len(unfinished)}/{len(specs)} trials finished in {summary['wall_seconds']:.0f} s"
        + (f"; not finished: {unfinished} (failed: {sorted(set(failed) & set(unfinished))})" if unfinished else "")
        + f"\nsummary: {results / experiment / 'summary.json'}"
    )
    return summary
