"""``python -m experiments headline``: the command line of :func:`experiments.headline.headline`.

Usage::

    python -m experiments headline [--results results] [--readme README.md] [--check]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from experiments import headline
from experiments.cli import plain_text


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments headline", description=plain_text(headline.__doc__).split("\n\n")[0]
    )
    parser.add_argument("--results", type=Path, default=headline.ROOT / "results", help="root of the result files")
    parser.add_argument("--readme", type=Path, default=headline.ROOT / "README.md", help="the file holding the markers")
    parser.add_argument("--check", action="store_true", help="exit 1 if the README's table is not the files'")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite the README's headline table (or, with ``--check``, return 1 when it is not the files')."""
    args = build_parser().parse_args(argv)
    text = args.readme.read_text()
    updated = headline.replace_block(text, headline.headline(args.results))
    if args.check:
        if updated != text:
            print(f"{args.readme}: the headline table is not the result files'; run python -m experiments headline")
            return 1
        return 0
    args.readme.write_text(updated)
    print(f"wrote the headline table of {args.readme}")
    return 0
