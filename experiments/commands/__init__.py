"""The command lines of ``python -m experiments VERB`` (``experiments/__main__.py``), one module per verb.

Each module is named after its verb (``results-format``: :mod:`experiments.commands.results_format`) and holds
only the verb's command line: its parser (``build_parser``), ``main(argv)`` and the glue from arguments to the
library call. The work is done by the library modules of :mod:`experiments`, which have no command line.
The flags that several verbs share are added here.
"""

from __future__ import annotations

import argparse

from experiments.evaluation import EVAL_SEED_BASE


def add_evaluation_flags(parser: argparse.ArgumentParser) -> None:
    """``--eval-episodes`` (default 10) and ``--eval-seed-start`` (default
    :data:`~experiments.evaluation.EVAL_SEED_BASE`), as the ``sweep`` and ``trial`` verbs take them."""
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument(
        "--eval-seed-start",
        type=int,
        default=EVAL_SEED_BASE,
        help="first env seed of the evaluation episodes (100000: tuning; 200000: held out)",
    )
