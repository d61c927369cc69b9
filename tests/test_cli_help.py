"""The front door ``python -m experiments VERB``, one command module per verb, and every command's --help in plain
text: no reST roles, double backticks or literal-block markers."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from experiments.__main__ import VERBS
from experiments.cli import plain_text

#: Every verb's command module, then the benchmarks' commands.
COMMANDS = [
    *(verb.module for verb in VERBS.values()),
    "benchmarks.run_all",
    "benchmarks.bench_ab",
    "benchmarks.bench_sweep",
]
ROOT = Path(__file__).resolve().parent.parent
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
    for verb, entry in VERBS.items():
        assert f"  {verb:<{max(map(len, VERBS))}}  {entry.summary}\n" in printed
        assert f"- ``{verb}``: {entry.summary}\n" in (front.__doc__ or ""), f"the front door's docstring lacks {verb}"
    assert front.main(["nonsense"]) == 2 and "unknown verb 'nonsense'" in capsys.readouterr().err
    assert front.main(["headline", "--check"]) == 0  # the verb runs its module's main with the rest


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_every_verb_is_a_command_module_named_after_it(verb: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Each verb's module is ``experiments.commands.<verb>`` with its ``main`` and ``build_parser``, and its
    ``--help`` through the front door names the verb."""
    from experiments import __main__ as front

    module = VERBS[verb].module
    assert module == f"experiments.commands.{verb.replace('-', '_')}"
    command = importlib.import_module(module)
    assert callable(command.main) and command.build_parser().prog == f"python -m experiments {verb}"
    with pytest.raises(SystemExit) as stopped:
        front.main([verb, "--help"])
    assert stopped.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: python -m experiments {verb} ")


def test_every_command_module_is_a_verb_and_no_library_module_has_a_command_line() -> None:
    """experiments/commands/ holds the verbs' modules and nothing else; the library modules of experiments/
    build no parser and run nothing as a script (experiments/__main__.py is the front door)."""
    folder = ROOT / "experiments"
    commands = {path.stem for path in (folder / "commands").glob("*.py")} - {"__init__"}
    assert commands == {verb.replace("-", "_") for verb in VERBS}, "every module of experiments/commands/ is a verb"
    command_line = re.compile(r"^import argparse|ArgumentParser|add_subparsers|__name__ == .__main__.", re.M)
    offenders = [
        path.name
        for path in sorted(folder.glob("*.py"))
        if path.name != "__main__.py" and command_line.search(path.read_text())
    ]
    assert offenders == [], f"library modules with a command line: {offenders}"
