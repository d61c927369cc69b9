"""``python -m experiments landscape``: the command line of :func:`experiments.landscape.landscape`.

Usage: ``python -m experiments landscape [--y 1400 1449] [--z 61 70] [--x 1500] [--episodes 10]
[--out landscape.json] [--results results/convergence] [--figure landscape.png] [KEY=VALUE ...]`` where each
``KEY=VALUE`` overrides a :class:`star_ris_uvaa.ScenarioConfig` field. ``--results`` marks on the figure
where each configuration's swarm ended (:func:`experiments.landscape.end_positions`).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from experiments import landscape
from experiments.cli import parse_overrides, verb_help
from star_ris_uvaa.scripted import HOLD_MODES


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m experiments landscape",
        description=verb_help(landscape.__doc__, __doc__),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--y", type=float, nargs="+", default=list(landscape.DEFAULT_Y), help="anchor y values (m)")
    parser.add_argument("--z", type=float, nargs="+", default=list(landscape.DEFAULT_Z), help="anchor altitudes (m)")
    parser.add_argument("--x", type=float, default=1500.0, help="anchor x (m)")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--hold", choices=HOLD_MODES, default="hover", help="how a formation holds once arrived")
    parser.add_argument("--out", type=Path, help="also write the rows as JSON")
    parser.add_argument("--results", type=Path, help="an experiment's results folder: mark where its swarms ended")
    parser.add_argument("--figure", type=Path, help="also draw the grid (and the end positions) as a PNG")
    parser.add_argument("--lone", type=float, nargs=2, metavar=("Y", "Z"), help="also: one UAV alone at (Y, Z) ...")
    parser.add_argument("--rest", type=float, nargs=2, metavar=("Y", "Z"), help="... the others at (Y, Z)")
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="ScenarioConfig overrides")
    return parser


def main(argv: Sequence[str] | None = None) -> list[dict[str, float]]:
    """Print the landscape of the command line (and the lone UAV's gain); write and draw it; return its rows."""
    parser = build_parser()
    args = parser.parse_args(argv)
    overrides = parse_overrides(args.overrides)
    if (args.lone is None) != (args.rest is None):
        parser.error("--lone and --rest go together")
    if args.lone is not None:
        alone = landscape.lone_uav(tuple(args.lone), tuple(args.rest), args.x, args.episodes, env_kwargs=overrides)
        together = landscape.lone_uav(tuple(args.rest), tuple(args.rest), args.x, args.episodes, env_kwargs=overrides)
        for name, result in (("all at --rest", together), ("one at --lone", alone)):
            print(f"{name}: " + ", ".join(f"{key} {value:.3f}" for key, value in result.items()) + " per slot")
        print(f"the lone UAV's own reward changes by {alone['lone_reward'] - together['lone_reward']:+.3f} per slot")
    rows = landscape.landscape(args.y, args.z, args.x, args.episodes, overrides, args.hold)
    print(landscape.format_grid(rows))
    print()
    print(landscape.format_grid(rows, "rate_mbps"))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"anchor_x_m": args.x, "episodes": args.episodes, "rows": rows}) + "\n")
    ends = landscape.end_positions(args.results) if args.results is not None else {}
    for label, (y, z) in ends.items():
        print(f"{label} ended at y = {y:.1f} m, z = {z:.1f} m")
    if args.figure is not None:
        print(landscape.draw_landscape(rows, args.figure, ends))
    return rows
