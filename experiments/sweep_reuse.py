"""Trials another experiment already trained: a sweep copies their result files instead of training them again.

Experiments declare the same trial under different labels: ``gamma``'s ``hmcd_gamma=0.9``, ``lr``'s
``hmcd_lr=0.0007`` and ``ablation``'s ``hmcd`` are each the convergence study's ``hmcd`` with a default spelled
out. A trial is a function of what its result file records (its algorithm, seed, budget and evaluation, and
the scenario and learner configuration it resolves to: :func:`experiments.trial.same_trial`), the premise on
which a sweep already counts a matching file at its own path as done: every trial runs on one torch thread
with every generator seeded, so on one machine the same trial gives the same file, bit for bit (across
machines, the same distribution: docs/statistics.md, "Reproducibility").

So before it trains, :func:`reuse_trials` looks in the other experiments' folders of the results root
(``<results>/<experiment>/<label>/seed_<s>/result.json``, the archive and other deeper folders left aside) for a
file of each trial still to run (under its label or another), and copies it to the trial's path with the trial's spec
and label and a ``reused_from`` field naming the file first trained (``<experiment>/<label>/seed_<s>``, kept
through copies of copies). Everything else (the series, ``commit``, ``train_seconds``) is the source's: the
copy says which code trained it and how long that took. ``--no-reuse`` trains every trial instead.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from experiments.result_files import read_result
from experiments.result_store import RESULT, ResultFileError, write_result
from experiments.sweep_results import result_path
from experiments.trial import (
    TrialSpec,
    recorded_hyperparams,
    recorded_scenario,
    resolved_hyperparams,
    resolved_scenario,
    same_trial,
)

#: The field of a copied result file that names the file first trained.
REUSED_FROM = "reused_from"
#: The spec fields a trial is compared on after resolving, and the one it may differ in.
_OVERRIDES = ("env_kwargs", "hyperparams")
_LABEL = "label"


def _key(spec: Mapping[str, Any], scenario: Mapping[str, Any], hyperparams: Mapping[str, Any]) -> str:
    """A trial's identity without its label: its spec's other fields, scenario and configuration as resolved."""
    fields = {key: value for key, value in spec.items() if key not in (*_OVERRIDES, _LABEL)}
    return json.dumps({"spec": fields, "scenario": scenario, "hyperparams": hyperparams}, sort_keys=True)


def trial_key(spec: TrialSpec) -> str:
    """The identity of a trial to run (:func:`_key` of its resolved scenario and configuration)."""
    stored = json.loads(json.dumps(asdict(spec)))
    return _key(stored, resolved_scenario(spec.env_kwargs), resolved_hyperparams(spec))


def file_key(result: Mapping[str, Any]) -> str | None:
    """The identity of the trial a result file records, or None for a file that does not record one whole
    (an older format, or not a result file)."""
    try:
        spec = result["spec"]
        if not isinstance(spec, Mapping):
            return None
        return _key(spec, recorded_scenario(result), recorded_hyperparams(result))
    except (KeyError, TypeError, ValueError):
        return None


def equivalent_files(results: Path, experiment: str, specs: Sequence[TrialSpec]) -> list[tuple[TrialSpec, Path]]:
    """Each spec that has a result file of its trial (under any label) in another experiment's folder of
    ``results``, with the first such file by path (files that do not parse are passed over).

    :param results: the results root.
    :param experiment: the sweep's own folder, left out (its files are
        :func:`~experiments.sweep_results.scan_trials`'s).
    """
    wanted: dict[str, list[TrialSpec]] = {}
    for spec in specs:
        wanted.setdefault(trial_key(spec), []).append(spec)
    found: list[tuple[TrialSpec, Path]] = []
    if not wanted:
        return found
    for path in sorted(results.glob(f"*/*/seed_*/{RESULT}")):
        if path.parents[2].name == experiment:
            continue
        try:
            raw = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        key = file_key(raw) if isinstance(raw, Mapping) else None
        if key in wanted:
            found.extend((spec, path) for spec in wanted.pop(key))
        if not wanted:
            break
    return found


def copy_result(source: Path, spec: TrialSpec, destination: Path, results: Path) -> dict[str, Any]:
    """Copy the checked result file ``source`` (and its series) to ``destination`` as a file of ``spec``, with
    :data:`REUSED_FROM` naming the file first trained (relative to ``results``); return the copy.

    :raises ResultFileError: for a source that does not read back (a damaged sidecar, say).
    :raises ValueError: for a source that is not of ``spec``'s trial (under any label).
    """
    result = read_result(source)
    origin = result.get(REUSED_FROM) or str(source.parent.relative_to(results))
    copied = {**result, "spec": json.loads(json.dumps(asdict(spec))), _LABEL: spec.label, REUSED_FROM: origin}
    if not same_trial(copied, spec):
        raise ValueError(f"{source} is not a result of {spec.run_name}'s trial")
    destination.parent.mkdir(parents=True, exist_ok=True)
    write_result(destination, copied)
    return copied


def reuse_trials(results: Path, experiment: str, todo: Sequence[TrialSpec]) -> list[TrialSpec]:
    """Copy a file of each trial in ``todo`` that another experiment's folder holds (under any label) to the
    trial's path (:func:`equivalent_files`, :func:`copy_result`), printing a line for each; return the trials
    still to train."""
    copied: set[int] = set()
    for spec, source in equivalent_files(results, experiment, todo):
        destination = result_path(results, experiment, spec)
        try:
            copy_result(source, spec, destination, results)
        except (ResultFileError, ValueError) as error:
            print(f"{spec.run_name}: not reused from {source} ({error}); it trains")
            continue
        copied.add(id(spec))
        print(f"{spec.run_name}: reused {source.parent.relative_to(results)} (the same trial, from another experiment)")
    return [spec for spec in todo if id(spec) not in copied]
