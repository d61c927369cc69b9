"""``python -m experiments references``: the command line of :mod:`experiments.references`.

Usage::

    python -m experiments references search  [--scenario default blocked ...] [--trials 100] [--episodes 10]
    python -m experiments references measure [--scenario ...] [--episodes 20]
    python -m experiments references oracle  [--scenario ...] [--episodes 3] [--controllers atso cophase]
    python -m experiments references parts   [--scenario ...] [--episodes 10] [--draws 3]
    python -m experiments references ablate  --set FIELD=VALUE [--scenario ...] [--episodes 20]
    python -m experiments references report  [--scenario ...]

``parts`` (:mod:`experiments.oracle_parts`) splits the causal oracle's margin over ``best_scripted`` into what
its move search and its excitation search add, and prints the table. ``ablate``
(:mod:`experiments.reference_ablation`) flies ``best_scripted`` with one parameter changed on the tuning and
held-out episodes, and prints the table.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from experiments import oracle_parts, reference_ablation, references
from experiments.cli import verb_help


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments references",
        description=verb_help(references.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("command", choices=["search", "measure", "oracle", "parts", "ablate", "report"])
    parser.add_argument("--scenario", nargs="+", default=["default", "blocked"], choices=sorted(references.SCENARIOS))
    parser.add_argument(
        "--episodes", type=int, default=None, help="search 10, measure 20, oracle 3, parts 10, ablate 20"
    )
    parser.add_argument("--trials", type=int, default=100, help="search: Optuna trials per scenario")
    parser.add_argument("--force", action="store_true", help="search: redo a scenario already in the file")
    parser.add_argument("--storage", default=None, help="search: an Optuna storage (sqlite:///FILE) to resume from")
    parser.add_argument("--controllers", nargs="+", default=["atso", "cophase"], help="oracle: STAR-RIS controllers")
    parser.add_argument("--draws", type=int, default=3, help="oracle, parts: fresh channel draws of the causal oracle")
    parser.add_argument("--set", dest="setting", default=None, help="ablate: FIELD=VALUE of FormationParameters")
    parser.add_argument("--horizon", type=int, default=1, help="oracle: slots each candidate is scored over")
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Run the subcommand of the command line on each of its scenarios."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.command == "parts" and args.episodes is not None and args.episodes < 2:
        parser.error(f"--episodes must be >= 2 for parts (its differences need a spread), got {args.episodes}")
    if args.draws < 1:
        parser.error(f"--draws must be >= 1, got {args.draws}")
    if args.command == "ablate":
        if args.setting is None:
            parser.error("ablate needs --set FIELD=VALUE")
        if args.episodes is not None and args.episodes < 2:
            parser.error(f"--episodes must be >= 2 for ablate (its differences need a spread), got {args.episodes}")
        try:
            field, value = reference_ablation.parse_setting(args.setting)
        except ValueError as error:
            parser.error(str(error))
    for name in args.scenario:
        if args.command == "search":
            key = references.search_done(name)
            if key is not None and not args.force and args.storage is None:
                print(f"{name}: parameters already found ({key}); --force to search again")
                continue
            entry = references.search(name, args.trials, args.episodes or 10, args.storage)
            print(f"{name}: best tuning reward {entry['tuning']['mean_episode_reward']:.1f}: {entry['parameters']}")
        elif args.command == "measure":
            result = references.measure(name, args.episodes or 20)
            print(name, {n: r["mean"]["episode_reward"] for n, r in result["references"].items()})
        elif args.command == "oracle":
            references.measure_oracles(
                name, args.episodes or 3, args.controllers, draws=args.draws, horizon=args.horizon
            )
        elif args.command == "parts":
            oracle_parts.measure_parts(name, args.episodes or 10, draws=args.draws)
            print(oracle_parts.parts_report(name))
        elif args.command == "ablate":
            reference_ablation.measure_ablation(name, field, value, args.episodes or 20)
    if args.command == "ablate":
        print(reference_ablation.ablation_report(field))
    if args.command == "report":
        print(references.report(args.scenario))
