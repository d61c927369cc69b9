"""``python -m sb3_hmcd.record_video`` / ``hmcd-record-video``: rl_zoo3's ``record_video`` with the sb3_hmcd algorithms.

rl_zoo3's script loads a trained run, makes the env with ``render_mode="rgb_array"`` and records ``-n``
steps with SB3's ``VecVideoRecorder`` (an ``.mp4`` in ``-o``, default ``<run>/videos``). Every one of its
flags works (``--algo``, ``--env``, ``-f``, ``--exp-id``, ``--load-best``, ``--load-checkpoint``, ``-n``,
``--env-kwargs``, ``--deterministic``, ``--seed``, ...), with the defaults of ``sb3_hmcd.enjoy``:
``--algo hmcd``, ``--env StarRisUvaa-v0``, ``-f logs``. The algorithms are registered as for ``train``
(:func:`sb3_hmcd.zoo.register`). rl_zoo3's script has no ``--gym-packages``; this launcher reads one and
imports each module by name as rl_zoo3's ``train`` does (``star_ris_uvaa`` always; this package never
imports the simulator itself).

Example: ``python -m sb3_hmcd.record_video --algo hmcd -f logs --exp-id 1 -n 100 -o videos``.
"""

from __future__ import annotations

import importlib
import runpy
import sys
from collections.abc import Sequence

from . import zoo
from .zoo_cli import DEFAULT_ALGO, DEFAULT_ENV, DEFAULT_LOG_FOLDER, ENV_PACKAGE, patched_argv, read_options

__all__ = ["main", "prepare_argv"]


def prepare_argv(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """rl_zoo3 ``record_video`` arguments for ``argv`` (defaults first, so the user's flags win) without
    ``--gym-packages``, and the modules to import (:data:`~sb3_hmcd.zoo_cli.ENV_PACKAGE` first)."""
    args = list(argv)
    known = read_options(args, (("--gym-packages",), {"nargs": "+", "default": []}))
    packages = [ENV_PACKAGE, *(p for p in known.gym_packages if p != ENV_PACKAGE)]
    kept: list[str] = []
    skipping = False
    for arg in args:
        if arg == "--gym-packages" or arg.startswith("--gym-packages="):
            skipping = arg == "--gym-packages"
            continue
        if skipping and not arg.startswith("-"):
            continue
        skipping = False
        kept.append(arg)
    defaults = ["--algo", DEFAULT_ALGO, "--env", DEFAULT_ENV, "-f", DEFAULT_LOG_FOLDER]
    return defaults + kept, packages


def main(argv: Sequence[str] | None = None) -> None:
    """Record a video of a trained agent through rl_zoo3's ``record_video`` script.

    :param argv: command-line arguments without the program name; default ``sys.argv[1:]``.
    """
    args, packages = prepare_argv(sys.argv[1:] if argv is None else argv)
    zoo.register()
    for package in packages:
        importlib.import_module(package)
    with patched_argv(["hmcd-record-video", *args]):
        runpy.run_module("rl_zoo3.record_video", run_name="__main__")


if __name__ == "__main__":
    main()
