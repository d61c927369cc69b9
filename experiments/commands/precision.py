"""``python -m experiments precision``: the command line of :func:`experiments.precision.measure`.

Usage::

    python -m experiments precision [--scenario default] [--episodes 10] [--held-out]
        [--position 0 0.005 0.01 0.02 0.05 0.1 0.5] [--axis 0 0.1 0.5 1 2 5 90] [--excitation 0 0.1 0.3]
        [--off_line 0 1 2 4 6 8]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from experiments import precision
from experiments.cli import verb_help
from experiments.references import SCENARIOS
from star_ris_uvaa.config import ScenarioConfig


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments precision",
        description=verb_help(precision.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--scenario", default="default", choices=sorted(SCENARIOS))
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes (default 10)")
    parser.add_argument("--held-out", action="store_true", help="held-out episodes (default: tuning episodes)")
    for perturbation, values in precision.DEFAULT_LEVELS.items():
        parser.add_argument(
            f"--{perturbation}",
            type=float,
            nargs="*",
            default=list(values),
            help=f"levels ({precision.UNITS[perturbation]})",
        )
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Measure the perturbations of the command line; print their table."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    levels = {name: getattr(args, name) for name in precision.PERTURBATIONS}
    n_uavs = ScenarioConfig.from_kwargs(**SCENARIOS[args.scenario]).n_uavs
    for name, values in levels.items():
        problems = [problem for v in values if (problem := precision.level_problem(name, v, n_uavs))]
        if problems:
            parser.error(f"--{name}: {problems[0]}")
    print(precision.table(precision.measure(args.scenario, args.episodes, levels, args.held_out)))
