"""One front door for the experiments: ``python -m experiments VERB [ARGS ...]``.

Each verb is the ``main(argv)`` of its module in :mod:`experiments.commands` (named after the verb), which
holds only its command line: the parser and the glue from arguments to the library call that does the work
(docs/architecture.md, "Entry points"). ``python -m experiments VERB --help`` shows a verb's options. The
verbs:

- ``sweep``: an experiment's trials on Ray Tune (or in this process), checkpointed and resumable
- ``report``: docs/results.md and its figures from the result files
- ``headline``: the README's headline table from the result files
- ``trial``: one training run of one policy and seed, and its result file
- ``train``: the main job of make train: HMCD trained, compared with RandomAgent and the references
- ``figure``: a paper figure's trials run in this process, then its figure
- ``episode``: one episode with random UAV actions
- ``landscape``: the reward of formations held across the flight box
- ``references``: the strongest scripted references and the oracle bounds
- ``precision``: how much of best_scripted's reward survives position, axis and excitation errors
- ``results-format``: result files and summaries of an older format rewritten in today's
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any, NamedTuple


class Verb(NamedTuple):
    """A verb's command module (its ``main(argv)`` runs the verb) and its one-line description."""

    module: str
    summary: str


#: Verb -> its command module and description, in the order ``--help`` lists them.
VERBS: dict[str, Verb] = {
    "sweep": Verb(
        "experiments.commands.sweep",
        "an experiment's trials on Ray Tune (or in this process), checkpointed and resumable",
    ),
    "report": Verb("experiments.commands.report", "docs/results.md and its figures from the result files"),
    "headline": Verb("experiments.commands.headline", "the README's headline table from the result files"),
    "trial": Verb("experiments.commands.trial", "one training run of one policy and seed, and its result file"),
    "train": Verb(
        "experiments.commands.train",
        "the main job of make train: HMCD trained, compared with RandomAgent and the references",
    ),
    "figure": Verb("experiments.commands.figure", "a paper figure's trials run in this process, then its figure"),
    "episode": Verb("experiments.commands.episode", "one episode with random UAV actions"),
    "landscape": Verb("experiments.commands.landscape", "the reward of formations held across the flight box"),
    "references": Verb("experiments.commands.references", "the strongest scripted references and the oracle bounds"),
    "precision": Verb(
        "experiments.commands.precision",
        "how much of best_scripted's reward survives position, axis and excitation errors",
    ),
    "results-format": Verb(
        "experiments.commands.results_format",
        "result files and summaries of an older format rewritten in today's",
    ),
}


def usage() -> str:
    """The verbs, one per line with its description, as ``--help`` prints them."""
    width = max(map(len, VERBS))
    lines = ["usage: python -m experiments VERB [ARGS ...]", "", "verbs:"]
    lines += [f"  {verb:<{width}}  {entry.summary}" for verb, entry in VERBS.items()]
    return "\n".join([*lines, "", "python -m experiments VERB --help shows a verb's options."])


def main(argv: Sequence[str] | None = None) -> Any:
    """Run a verb with the remaining arguments; print the verbs for no verb or ``--help``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(usage())
        return 0
    verb, rest = args[0], args[1:]
    if verb not in VERBS:
        print(f"unknown verb {verb!r}\n\n{usage()}", file=sys.stderr)
        return 2
    return importlib.import_module(VERBS[verb].module).main(rest)


if __name__ == "__main__":
    result = main()
    sys.exit(result if isinstance(result, int) else 0)
