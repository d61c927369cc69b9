"""What the sweep checks before Ray starts: every trial's learner configuration, the folders it writes.

A bad ``--param`` (an unknown key, ``batch_size=-5``) used to be found inside each trial, retried
``--max-failures`` times and reported as a missing trial; a read-only ``--results`` was found after the
training. :func:`preflight` finds both in the driver, in seconds, and stops the command with every problem
named (:class:`SystemExit`, exit status 1).

The learner check is the learners' own: each distinct configuration is constructed as the trial would
construct it (``zoo_configs/<algo>.yml`` with the overrides, rl_zoo3's conversion, the algorithm's
constructor, which refuses unknown keywords) without building networks or buffers
(``_init_setup_model=False``), then its ``_check_hyperparameters`` runs (the range checks that
``_setup_model`` runs first in a trial).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments.trial import TrialSpec

__all__ = ["check_learners", "check_writable", "preflight"]


def _learner_problem(spec: TrialSpec) -> str | None:
    """Why the learner of ``spec`` cannot be built, or None."""
    from experiments.algorithms import algorithm_class
    from experiments.zoo_config import make_env, zoo_hyperparams
    from star_ris_uvaa.scripted import SCRIPTED_POLICIES, make_scripted_policy

    env = make_env(spec.env_kwargs)
    try:
        policy, kwargs, _ = zoo_hyperparams(spec.algo, spec.hyperparams)
        warmup = kwargs.get("warmup_policy")
        if isinstance(warmup, str):  # the trial flies a scripted reference as the warm-up
            if warmup not in SCRIPTED_POLICIES:
                return f"warmup_policy must name a scripted policy {sorted(SCRIPTED_POLICIES)}, got {warmup!r}"
            kwargs["warmup_policy"] = make_scripted_policy(warmup, env)
        cls: Any = algorithm_class(spec.algo)
        model = cls(policy, env, seed=spec.seed, device="cpu", verbose=0, _init_setup_model=False, **kwargs)
        check = getattr(model, "_check_hyperparameters", None)
        if check is not None:
            check()
    except (TypeError, ValueError, KeyError) as error:
        return f"{type(error).__name__}: {error}"
    finally:
        env.close()
    return None


def check_learners(specs: Sequence[TrialSpec]) -> list[str]:
    """The problems of the trials' learner configurations, one line per distinct configuration at fault.

    :param specs: the sweep's trials (untrained ones are skipped; seeds of one configuration are checked once).
    """
    seen: set[str] = set()
    problems = []
    for spec in specs:
        if not spec.trained:
            continue
        key = json.dumps([spec.algo, spec.env_kwargs, spec.hyperparams], sort_keys=True, default=str)
        if key in seen:
            continue
        seen.add(key)
        problem = _learner_problem(spec)
        if problem is not None:
            overrides = ", ".join(f"{k}={v!r}" for k, v in spec.hyperparams.items()) or "no overrides"
            problems.append(f"{spec.label} ({spec.algo}, --param {overrides}): {problem}")
    return problems


def check_writable(folder: Path, what: str) -> str | None:
    """Why ``folder`` (created if missing) cannot take new files, or None; tried with a real file.

    :param what: the option that names the folder, for the message (``--results``).
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, probe = tempfile.mkstemp(dir=folder, prefix=".write-check-")
        os.close(handle)
        os.unlink(probe)
    except OSError as error:
        return f"{what} {folder} is not writable ({error.strerror or error}): nothing would be kept"
    return None


def preflight(
    specs: Sequence[TrialSpec],
    results: Path,
    experiment: str,
    storage: str | None,
    *,
    checkpoint_every: int,
    workers: int | None,
    max_failures: int,
) -> None:
    """Everything the sweep can check before Ray starts.

    :param specs: the trials.
    :param results: root of the result files (``<results>/<experiment>`` must be writable).
    :param storage: the Tune storage (a local path must be writable; a URI is checked by Tune); None: none (the
        trials run in-process).
    :param checkpoint_every: slots between checkpoints (a multiple of every trial's horizon, >= 0).
    :param workers: local CPUs / concurrent trials (>= 0 when given; 0: in-process).
    :param max_failures: restarts of a trial (>= 0).
    :raises SystemExit: listing every problem found.
    """
    problems = []
    if workers is not None and workers < 0:
        problems.append(f"--workers must be >= 0, got {workers}")
    if max_failures < 0:
        problems.append(f"--max-failures must be >= 0, got {max_failures}")
    horizons = sorted({spec.horizon for spec in specs})
    if checkpoint_every < 0 or any(checkpoint_every % horizon for horizon in horizons):
        shown = ", ".join(map(str, horizons))
        problems.append(f"--checkpoint-every {checkpoint_every} is not a multiple >= 0 of the horizon {shown}")
    problems += filter(None, [check_writable(results / experiment, "--results")])
    if storage is not None and "://" not in storage:
        problems += filter(None, [check_writable(Path(storage), "--storage")])
    problems += check_learners(specs)
    if problems:
        raise SystemExit("the sweep did not start:\n  " + "\n  ".join(problems))
