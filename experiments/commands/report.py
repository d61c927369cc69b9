"""``python -m experiments report``: the command line of :func:`experiments.report.build_report`.

Usage::

    python -m experiments report [--results results] [--docs outputs/report]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import report, verdicts
from experiments.cli import verb_help


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments report",
        description=verb_help(report.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--results", type=Path, default=report.ROOT / "results", help="root of the result files")
    parser.add_argument(
        "--docs",
        type=Path,
        default=Path("outputs") / "report",
        help="where results.md and figures/ go (default outputs/report; make report writes the committed docs/)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Write the report; print where it went, with its count of each verdict; return what was written."""
    args = build_parser().parse_args(argv)
    written = report.build_report(args.results, args.docs)
    counts: dict[str, int] = {}
    for row in written["claims"]:
        counts[row["verdict"]] = counts.get(row["verdict"], 0) + 1
    counts = {verdict: counts[verdict] for verdict in verdicts.VERDICTS if verdict in counts}
    print(
        f"wrote {written['markdown']} ({', '.join(f'{n} {v}' for v, n in counts.items())}) and "
        f"{sum(len(v) for v in written['figures'].values())} figures"
    )
    return written
