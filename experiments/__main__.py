"""One front door for the experiments: ``python -m experiments VERB [ARGS ...]``.

Each verb is a command of its own module, run with the remaining arguments (``python -m experiments VERB
--help`` shows its options):

- ``sweep``: an experiment's trials on Ray Tune (experiments.sweep);
- ``report``: results.md and the figures from the result files (experiments.report);
- ``headline``: the README's headline table from the result files (experiments.headline);
- ``trial``: one training run and its result file (experiments.trial);
- ``train``: the main job of ``make train`` (experiments.main_job);
- ``figure``: a paper figure's trials run in-process by the sweep's runner, then its figure (experiments.paper);
- ``episode``: one episode with random UAV actions (experiments.one_episode);
- ``landscape``: the reward of fixed formations across the flight box (experiments.landscape);
- ``references``: the strongest scripted references and the oracle bounds (experiments.references);
- ``precision``: how much of ``best_scripted``'s reward survives position, axis and excitation errors
  (experiments.precision);
- ``results-format``: result files and summaries of an older format rewritten in today's
  (experiments.results_format).

The modules stay runnable as ``python -m experiments.<module>``.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import Any

#: Verb -> the module whose ``main(argv)`` runs it.
VERBS: dict[str, str] = {
    "sweep": "experiments.sweep",
    "report": "experiments.report",
    "headline": "experiments.headline",
    "trial": "experiments.trial",
    "train": "experiments.main_job",
    "figure": "experiments.paper",
    "episode": "experiments.one_episode",
    "landscape": "experiments.landscape",
    "references": "experiments.references",
    "precision": "experiments.precision",
    "results-format": "experiments.results_format",
}


def usage() -> str:
    """The verbs, one per line, as ``--help`` prints them."""
    width = max(map(len, VERBS))
    lines = ["usage: python -m experiments VERB [ARGS ...]", "", "verbs:"]
    lines += [f"  {verb:<{width}}  python -m {module}" for verb, module in VERBS.items()]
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
    return importlib.import_module(VERBS[verb]).main(rest)


if __name__ == "__main__":
    result = main()
    sys.exit(result if isinstance(result, int) else 0)
