"""``python -m experiments episode``: the command line of :func:`experiments.one_episode.run_episode`.

Usage: ``python -m experiments episode [--seed 0] [--save EPISODE.npz] [--html EPISODE.html] [key=value ...]``
where each ``key=value`` overrides a :class:`star_ris_uvaa.ScenarioConfig` field (e.g.
``ris_controller=cophase``). ``--save`` writes the episode (:mod:`star_ris_uvaa.episode`), ``--html`` its
interactive viewer (:mod:`star_ris_uvaa.view`; the episode file goes beside it).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from experiments import one_episode
from experiments.cli import parse_overrides, verb_help


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments episode",
        description=verb_help(one_episode.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", type=Path, help="write the episode to this .npz file")
    parser.add_argument("--html", type=Path, help="write the episode's interactive 3D viewer to this .html file")
    parser.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    """Run the episode of the command line; print its means (and where its files went)."""
    args = build_parser().parse_args(argv)
    save = args.save or (args.html.with_suffix(".npz") if args.html else None)
    summary = one_episode.run_episode(args.seed, save=save, **parse_overrides(args.overrides))
    print(f"one episode of {summary['slots']} slots, random UAV actions, seed {args.seed}")
    print(
        f"  mean sum rate      {summary['rate'] / 1e6:8.3f} Mbit/s "
        f"(K {summary['rate_k'] / 1e6:.3f}, J {summary['rate_j'] / 1e6:.3f})"
    )
    print(f"  mean UAV energy    {summary['energy']:8.1f} J per UAV per slot")
    print(f"  team reward        {summary['episode_reward']:8.1f} per episode (the sum over its slots)")
    print(f"  per slot           {summary['reward']:8.3f}, of which:")
    for name, value in summary["terms"].items():
        print(f"    {name:<22} {value:8.3f}")
    if save is not None:
        print(f"episode: {summary['episode_file']}")
    if args.html is not None:
        from star_ris_uvaa.view import write_episode_html

        page = write_episode_html(summary["episode_file"], args.html, title=f"random UAV actions, seed {args.seed}")
        print(f"viewer:  {page}")
