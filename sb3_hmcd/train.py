"""``python -m sb3_hmcd.train`` / ``hmcd-train``: rl_zoo3's ``train`` with the sb3_hmcd algorithms.

Every rl_zoo3 flag works as in ``python -m rl_zoo3.train`` (``--algo``, ``--env``, ``--conf-file``,
``--env-kwargs key:value``, ``-n``, ``--seed``, ``--eval-freq``, ``--save-freq``, ``--save-replay-buffer``,
``-i``, ``-P``, ``--track``, ``--wandb-project-name``, ``-optimize --storage --study-name``, ...). On top
of rl_zoo3 this launcher

- registers ``hmcd``, ``masac``, ``maddpg``, ``sal``, ``random`` (:func:`sb3_hmcd.zoo.register`) and uses
  :class:`sb3_hmcd.zoo.ExperimentManager` (a run folder of its own per run; checkpoints written as
  consistent pairs; ``-i`` keeps the counters and the checked replay buffer);
- ``-i <run folder>`` resumes from that folder's newest complete checkpoint (model and replay buffer,
  :func:`sb3_hmcd.checkpoints.newest_complete_pair`) and prints which it took and what it skipped;
- ``--resume-without-buffer`` (this launcher's own flag) lets ``-i`` continue with an empty replay
  buffer when the model has no matching one; without it that is an error;
- defaults ``--algo hmcd``, ``--env StarRisUvaa-v0`` and ``--conf-file <CONFIG_DIR>/<algo>.yml`` (the
  paper's hyperparameters in ``zoo_configs/``, shipped in the wheel as ``sb3_hmcd/zoo_configs``; when the
  folder has one), and always adds ``star_ris_uvaa`` to ``--gym-packages``
  (a module name, imported by rl_zoo3; this package never imports the simulator);
- with ``--track``, runs Weights & Biases offline (``WANDB_MODE=offline``) unless the user configured
  wandb (``WANDB_MODE`` or ``WANDB_API_KEY`` set, a ``wandb login`` entry in ``~/.netrc``, or a ``mode``
  in a wandb settings file), and finishes the run when training returns.

Example: ``python -m sb3_hmcd.train --algo hmcd -n 2000 -P --env-kwargs n_uavs:2 horizon:20``.
"""

from __future__ import annotations

import contextlib
import netrc
import os
import sys
from collections.abc import MutableMapping, Sequence
from pathlib import Path

from . import checkpoints, zoo
from .zoo_cli import DEFAULT_ALGO, DEFAULT_ENV, ENV_PACKAGE, patched_argv, read_options, with_env_package

__all__ = [
    "CONFIG_DIR",
    "DEFAULT_ALGO",
    "DEFAULT_ENV",
    "ENV_PACKAGE",
    "RESUME_WITHOUT_BUFFER",
    "main",
    "prepare_argv",
    "resolve_trained_agent",
    "wandb_offline_by_default",
]

#: The rl-zoo configs with the paper's hyperparameters: the repository's ``zoo_configs/``, reached through the
#: package's ``zoo_configs`` link (in a clone or an editable install) or its copy in a wheel.
CONFIG_DIR = Path(__file__).resolve().parent / "zoo_configs"
#: This launcher's flag (not rl_zoo3's): ``-i`` may continue without a (matching) replay buffer.
RESUME_WITHOUT_BUFFER = "--resume-without-buffer"


def prepare_argv(argv: Sequence[str]) -> list[str]:
    """The rl_zoo3 ``train`` arguments for ``argv``: this package's defaults first (so the user's own
    flags win, even abbreviated), the env package added to ``--gym-packages``."""
    args = list(argv)
    known = read_options(
        args,
        (("--algo",), {"default": DEFAULT_ALGO}),
        (("-conf", "--conf-file"), {"default": None}),
        (("--gym-packages",), {"nargs": "+", "default": None}),
    )
    defaults = ["--algo", DEFAULT_ALGO, "--env", DEFAULT_ENV]
    config = CONFIG_DIR / f"{known.algo}.yml"
    if known.conf_file is None and config.is_file():
        defaults += ["--conf-file", str(config)]
    return with_env_package(defaults + args, known.gym_packages)


def resolve_trained_agent(argv: list[str], need_replay_buffer: bool = True) -> list[str]:
    """``argv`` with a run folder given to ``-i`` replaced by its newest complete checkpoint.

    :raises sb3_hmcd.checkpoints.CheckpointError: when the folder has no complete checkpoint.
    """
    trained = read_options(argv, (("-i", "--trained-agent"), {"default": ""})).trained_agent
    if not trained or not os.path.isdir(trained):
        return argv
    pair, skipped = checkpoints.newest_complete_pair(trained, need_replay_buffer=need_replay_buffer)
    for reason in skipped:
        print(f"Skipping {reason}")
    print(
        f"Resuming from the newest complete checkpoint of {trained}: {pair.model} (replay buffer {pair.replay_buffer})"
    )
    return [*argv, "--trained-agent", str(pair.model)]  # the last occurrence wins in argparse


def _wandb_settings_mode() -> bool:
    """Whether a wandb settings file (global or in ``./wandb``) sets a ``mode``."""
    config_dir = Path(os.environ.get("WANDB_CONFIG_DIR", Path.home() / ".config" / "wandb"))
    for path in (config_dir / "settings", Path(os.environ.get("WANDB_DIR", ".")) / "wandb" / "settings"):
        with contextlib.suppress(OSError):
            if any(line.split("=")[0].strip() == "mode" for line in path.read_text().splitlines()):
                return True
    return False


def wandb_offline_by_default(environ: MutableMapping[str, str] | None = None) -> bool:
    """Set ``WANDB_MODE=offline`` unless the user configured wandb; return whether it was set."""
    environ = os.environ if environ is None else environ
    if "WANDB_MODE" in environ or environ.get("WANDB_API_KEY"):
        return False
    with contextlib.suppress(FileNotFoundError, netrc.NetrcParseError, OSError):
        if netrc.netrc(environ.get("NETRC")).authenticators("api.wandb.ai"):
            return False
    if _wandb_settings_mode():
        return False
    environ["WANDB_MODE"] = "offline"
    return True


def _finish_wandb() -> None:
    wandb = sys.modules.get("wandb")
    if wandb is not None and getattr(wandb, "run", None) is not None:
        wandb.finish()


def main(argv: Sequence[str] | None = None) -> None:
    """Train (or ``-optimize``) through rl_zoo3's ``train()``.

    :param argv: command-line arguments without the program name; default ``sys.argv[1:]``.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    without_buffer = RESUME_WITHOUT_BUFFER in args
    args = prepare_argv([arg for arg in args if arg != RESUME_WITHOUT_BUFFER])
    args = resolve_trained_agent(args, need_replay_buffer=not without_buffer)
    track = read_options(args, (("--track",), {"action": "store_true"})).track
    if track and wandb_offline_by_default():
        print("wandb: offline mode (WANDB_MODE=offline); `wandb sync wandb/offline-run-*` uploads later")
    zoo.register()
    zoo.install_experiment_manager(resume_without_buffer=without_buffer)
    import rl_zoo3.train

    try:
        with patched_argv(["hmcd-train", *args]):
            rl_zoo3.train.train()
    finally:
        if track:
            _finish_wandb()


if __name__ == "__main__":
    main()
