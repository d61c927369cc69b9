"""``python -m experiments results-format``: the command line of :func:`experiments.results_format.convert`.

Usage::

    python -m experiments results-format PATH [PATH ...]

Each ``PATH`` is a ``result.json``, a ``summary.json`` or a folder (every one of both below it).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from experiments import results_format
from experiments.cli import verb_help
from experiments.result_files import ResultFileError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments results-format",
        description=verb_help(results_format.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("paths", type=Path, nargs="+", help="result.json / summary.json files or folders")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Convert the files of the command line; print each one converted."""
    args = build_parser().parse_args(argv)
    try:
        changed = results_format.convert(args.paths)
    except ResultFileError as error:
        raise SystemExit(f"not converted:\n{error}") from error
    for path in changed:
        print(f"converted {path}")
    unchanged = len(results_format.files(args.paths)) - len(changed)
    print(f"{len(changed)} file(s) converted, {unchanged} already in today's format")
    return 0
