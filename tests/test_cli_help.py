"""Every command's --help is plain text: no reST roles, double backticks or literal-block markers."""

from __future__ import annotations

import importlib
import re

import pytest

from experiments.cli import plain_text

COMMANDS = [
    "experiments.sweep",
    "experiments.report",
    "experiments.trial",
    "experiments.main_job",
    "experiments.one_episode",
    "experiments.paper",
    "experiments.landscape",
    "experiments.references",
    "experiments.precision",
    "experiments.headline",
    "benchmarks.run_all",
    "benchmarks.bench_ab",
    "benchmarks.bench_sweep",
]
MARKUP = re.compile(r"``|:(func|class|mod|data|meth|attr):`|::\n")


def test_plain_text_removes_rest_markup() -> None:
    doc = (
        "Use :func:`~experiments.stats.interval` or :class:`experiments.trial.TrialSpec` with ``--seeds``.\n\nUsage::\n"
    )
    assert plain_text(doc) == "Use interval or experiments.trial.TrialSpec with --seeds.\n\nUsage:\n"
    assert plain_text(None) == ""


@pytest.mark.parametrize("module", COMMANDS)
def test_help_is_plain_text(module: str, capsys: pytest.CaptureFixture[str]) -> None:
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as stopped:
        main(["--help"]) if module != "benchmarks.bench_sweep" else _bare_help(module)
    assert stopped.value.code == 0
    printed = capsys.readouterr().out
    assert "usage:" in printed and not MARKUP.search(printed), printed[:400]


def _bare_help(module: str) -> None:
    import sys

    argv, sys.argv = sys.argv, [module, "--help"]
    try:
        importlib.import_module(module).main()
    finally:
        sys.argv = argv


def test_one_front_door_lists_and_runs_every_verb(capsys: pytest.CaptureFixture[str]) -> None:
    from experiments import __main__ as front

    assert front.main(["--help"]) == 0
    printed = capsys.readouterr().out
    assert all(f"  {verb}" in printed and module in printed for verb, module in front.VERBS.items())
    for module in front.VERBS.values():
        assert callable(importlib.import_module(module).main)
    assert front.main(["nonsense"]) == 2 and "unknown verb 'nonsense'" in capsys.readouterr().err
    assert front.main(["headline", "--check"]) == 0  # the verb runs its module's main with the rest
