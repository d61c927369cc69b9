"""``python -m sb3_hmcd.enjoy`` / ``hmcd-enjoy``: rl_zoo3's ``enjoy`` with the sb3_hmcd algorithms.

Every rl_zoo3 ``enjoy`` flag works (``--algo``, ``--env``, ``-f``, ``--exp-id``, ``--load-best``,
``--load-checkpoint``, ``-n``, ``--env-kwargs``, ``--deterministic``, ...). Defaults differ from rl_zoo3's
where its own would not fit this project: ``--algo hmcd``, ``--env StarRisUvaa-v0``, ``-f logs`` (the
train launcher's log folder; rl_zoo3's default folder would try to download from the Hugging Face hub),
``--no-render`` (rl_zoo3's on-screen ``"human"`` rendering would pace every step; record an mp4 with
``python -m sb3_hmcd.record_video`` instead), and ``star_ris_uvaa`` is added to ``--gym-packages``.

Example: ``python -m sb3_hmcd.enjoy --algo hmcd -f logs --exp-id 1 -n 200``.

Viewer episodes on request: ``--env-kwargs record_episodes:"'episodes'"`` makes the env
(``StarRisUvaa-v0``'s ``record_episodes`` constructor keyword) save every episode that ``enjoy`` runs as
``episodes/episode_<index>.npz``; ``python -m star_ris_uvaa.view episodes/episode_0000.npz`` writes its
interactive 3D viewer page. (This package does not import the simulator: the recording is the env's.)
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from . import zoo
from .train import DEFAULT_ALGO, DEFAULT_ENV, patched_argv, read_options, with_env_package

__all__ = ["DEFAULT_LOG_FOLDER", "main", "prepare_argv"]

#: Where ``python -m sb3_hmcd.train`` saves runs by default (rl_zoo3's ``-f`` default).
DEFAULT_LOG_FOLDER = "logs"


def prepare_argv(argv: Sequence[str]) -> list[str]:
    """The rl_zoo3 ``enjoy`` arguments for ``argv`` (defaults first, so the user's flags win)."""
    args = list(argv)
    known = read_options(args, (("--gym-packages",), {"nargs": "+", "default": None}))
    defaults = ["--algo", DEFAULT_ALGO, "--env", DEFAULT_ENV, "-f", DEFAULT_LOG_FOLDER, "--no-render"]
    return with_env_package(defaults + args, known.gym_packages)


def main(argv: Sequence[str] | None = None) -> None:
    """Run a trained agent through rl_zoo3's ``enjoy()``.

    :param argv: command-line arguments without the program name; default ``sys.argv[1:]``.
    """
    args = prepare_argv(sys.argv[1:] if argv is None else argv)
    zoo.register()
    import rl_zoo3.enjoy

    with patched_argv(["hmcd-enjoy", *args]):
        rl_zoo3.enjoy.enjoy()


if __name__ == "__main__":
    main()
