"""What the zoo CLI wrappers share (``python -m sb3_hmcd.train``, ``.enjoy``, ``.record_video``): their defaults
and the handling of rl_zoo3's command line, so that no wrapper imports another."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator, Sequence

__all__ = [
    "DEFAULT_ALGO",
    "DEFAULT_ENV",
    "DEFAULT_LOG_FOLDER",
    "ENV_PACKAGE",
    "patched_argv",
    "read_options",
    "with_env_package",
]

#: Module that registers the environment (passed to rl_zoo3 as ``--gym-packages``; never imported here).
ENV_PACKAGE = "star_ris_uvaa"
DEFAULT_ENV = "StarRisUvaa-v0"
DEFAULT_ALGO = "hmcd"
#: rl_zoo3's log folder (``-f``), where ``enjoy`` and ``record_video`` look for trained agents.
DEFAULT_LOG_FOLDER = "logs"


def read_options(argv: Sequence[str], *specs: tuple[tuple[str, ...], dict]) -> argparse.Namespace:
    """Read a few options of ``argv`` the way rl_zoo3's parser will, ignoring the others."""
    parser = argparse.ArgumentParser(add_help=False)
    for flags, kwargs in specs:
        parser.add_argument(*flags, **kwargs)
    known, _ = parser.parse_known_args(list(argv))
    return known


@contextlib.contextmanager
def patched_argv(argv: Sequence[str]) -> Iterator[None]:
    """Run rl_zoo3's ``argparse``-based entry points on ``argv`` (restores ``sys.argv``)."""
    saved = sys.argv
    sys.argv = list(argv)
    try:
        yield
    finally:
        sys.argv = saved


def with_env_package(argv: list[str], known_packages: list[str] | None) -> list[str]:
    """``argv`` whose (last) ``--gym-packages`` list contains :data:`ENV_PACKAGE`."""
    packages = list(known_packages or [])
    if ENV_PACKAGE in packages:
        return argv
    return [*argv, "--gym-packages", ENV_PACKAGE, *packages]
