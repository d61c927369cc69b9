"""Checkpoints of a training trial: everything a resumed run needs to continue bit-identically.

A checkpoint is a folder in the zoo CLI's checkpoint format (:mod:`sb3_hmcd.checkpoints`: the model, its
replay buffer and a manifest with their sizes and SHA-256, written last as the commit record) with one
attachment that the manifest lists too:

- ``model.zip``: SB3's own ``save`` (network and optimizer states, the counters ``num_timesteps``,
  ``_episode_num``, ``_n_updates``, ``_current_progress_remaining``, ``_last_obs``,
  ``_last_episode_starts``, ``ep_info_buffer``);
- ``replay_buffer.pkl``: the pickled replay buffer (:class:`~sb3_hmcd.common.buffers.MultiAgentReplayBuffer`
  pickles its arrays at their fill and gives them back their capacity when loaded);
- ``state.pkl``: the training env as a pickled
  ``DummyVecEnv`` (the simulator with its ``rng`` bit generator, UAV / user state and STAR-RIS agent,
  SB3's ``Monitor`` counters), every random generator the training draws from (Python's ``random``,
  NumPy's global generator, torch's CPU generator, the algorithm's action-space generator that draws
  the warm-up actions), and the caller's ``extra`` values (curve points, training history, wall time);
- ``model.manifest.json`` (written last, so a folder without it, or with a file that differs from what it
  lists, is incomplete).

:func:`load_checkpoint` rebuilds the model with SB3's ``load(..., force_reset=False)`` and then puts every
generator back, since SB3's ``_setup_model`` re-seeds them. Checkpoints are taken between two ``learn``
calls at episode boundaries (:func:`experiments.trial.run_trial`), where nothing else is in flight.
"""

from __future__ import annotations

import copy
import pickle
import random
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_hmcd.checkpoints import CheckpointError, Pair, read_pair, save_pair
from sb3_hmcd.common.model_files import atomic_file

#: Bumped when the checkpoint layout changes; older checkpoints are refused rather than misread.
CHECKPOINT_VERSION = 2
MODEL, STATE = "model.zip", "state.pkl"


def rng_state(model: BaseAlgorithm) -> dict[str, Any]:
    """Every generator a training step can draw from, as plain picklable states."""
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),  # noqa: NPY002 - SB3's buffers and eq. 29 draw from the global generator
        "torch": th.random.get_rng_state(),
        "action_space": copy.deepcopy(model.action_space.np_random.bit_generator.state),
    }


def set_rng_state(model: BaseAlgorithm, state: Mapping[str, Any]) -> None:
    """Put back the generators of :func:`rng_state`."""
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])  # noqa: NPY002
    th.random.set_rng_state(state["torch"])
    model.action_space.np_random.bit_generator.state = state["action_space"]


def complete_pair(path: Path) -> Pair | None:
    """The checkpoint in the folder ``path`` when its manifest lists a model, a buffer and a state that are all
    intact (SHA-256 checked), else None."""
    try:
        pair = read_pair(path / MODEL, verify_digest=True)
    except CheckpointError:
        return None
    complete = pair.manifest is not None and pair.replay_buffer is not None and STATE in pair.attachments
    return pair if complete else None


def is_checkpoint(path: Path) -> bool:
    """Whether ``path`` holds a complete checkpoint (see :func:`complete_pair`)."""
    return complete_pair(path) is not None


def save_checkpoint(path: Path, model: BaseAlgorithm, extra: Mapping[str, Any]) -> Path:
    """Write a checkpoint of ``model`` (and ``extra``) into the folder ``path``, replacing what was there.

    :param path: the folder (created). The new checkpoint is written beside it and swapped in by renames, so
        that a process killed at any point leaves a complete checkpoint (the new or the previous one) behind,
        which :func:`checkpoint_folder` finds.
    :param model: an off-policy SB3 algorithm between two ``learn`` calls.
    :param extra: picklable values of the caller, given back by :func:`load_checkpoint`.
    :return: ``path``.
    """
    final, path = path, path.with_name(path.name + ".new")
    if path.exists():
        shutil.rmtree(path)
    path.mkdir(parents=True)
    state = {
        "version": CHECKPOINT_VERSION,
        "env": pickle.dumps(model.get_env()),
        "rng": rng_state(model),
        "extra": dict(extra),
    }
    with atomic_file(path / STATE) as stream:
        pickle.dump(state, stream)
    save_pair(model, path / MODEL, with_replay_buffer=True, attachments={STATE: path / STATE})
    previous = final.with_name(final.name + ".old")
    if previous.exists():
        shutil.rmtree(previous)
    if final.exists():
        final.rename(previous)
    path.rename(final)
    if previous.exists():
        shutil.rmtree(previous)
    return final


def checkpoint_folder(path: Path) -> Path | None:
    """The complete checkpoint at ``path``, or the one a killed :func:`save_checkpoint` left beside it, or None
    (a damaged or incomplete one is passed over for the next)."""
    for candidate in (path, path.with_name(path.name + ".new"), path.with_name(path.name + ".old")):
        if is_checkpoint(candidate):
            return candidate
    return None


def read_state(path: Path) -> dict[str, Any]:
    """The ``state.pkl`` of a checkpoint (checked for its version)."""
    with open(path / STATE, "rb") as stream:
        state: dict[str, Any] = pickle.load(stream)  # our own file, written by save_checkpoint
    if state.get("version") != CHECKPOINT_VERSION:
        raise ValueError(f"{path}: checkpoint version {state.get('version')}, this code reads {CHECKPOINT_VERSION}")
    return state


def load_checkpoint(path: Path, cls: type[BaseAlgorithm]) -> tuple[BaseAlgorithm, dict[str, Any]]:
    """Rebuild the model of :func:`save_checkpoint`, with its env, buffer and generators.

    :param path: the checkpoint folder.
    :param cls: the algorithm class.
    :return: the model, ready for ``learn(..., reset_num_timesteps=False)``, and the saved ``extra``.
    :raises ValueError: for an incomplete checkpoint or one of another algorithm
        (:class:`~sb3_hmcd.checkpoints.CheckpointError` or :class:`~sb3_hmcd.common.model_files.ModelFileError`).
    """
    pair = read_pair(path / MODEL, verify_digest=True)
    if pair.manifest is None or pair.replay_buffer is None or STATE not in pair.attachments:
        raise CheckpointError(f"{path}: not a complete checkpoint (model, replay buffer and {STATE} in a manifest)")
    state = read_state(path)
    model = cls.load(pair.model, env=pickle.loads(state["env"]), device="cpu", force_reset=False)
    # SB3's _setup_model re-seeded the env's pending reset seeds: use an untouched copy of the env.
    model.env = pickle.loads(state["env"])
    model.load_replay_buffer(pair.replay_buffer)  # type: ignore[attr-defined]
    if model.num_timesteps != pair.num_timesteps:
        raise ValueError(f"{path}: model at {model.num_timesteps} slots, manifest at {pair.num_timesteps}")
    set_rng_state(model, state["rng"])
    return model, dict(state["extra"])
