"""Checkpoints as consistent pairs of model and replay buffer, and resuming from the newest complete one.

A checkpoint (``rl_model_<N>_steps.zip``, or a run's final ``<env>.zip``) is written by :func:`save_pair`:
its replay buffer first (``rl_model_replay_buffer_<N>_steps.pkl`` / ``replay_buffer.pkl``), then the model,
each atomically (:func:`~sb3_hmcd.common.model_files.atomic_file`), then a manifest
``<model stem>.manifest.json`` with the size and SHA-256 of both files (and of any attachment the caller
wrote beside them, such as a trial's ``state.pkl``, :mod:`experiments.trial_state`). The manifest is the
commit record: a kill at any moment leaves either a complete, listed pair or no manifest for that checkpoint.

:func:`read_pair` checks a checkpoint against its manifest (a truncated or replaced file is named; in a
folder of this version, one with manifests, a checkpoint without its manifest was never completed and is
refused); :func:`newest_complete_pair` picks the newest checkpoint of a run folder that passes every check,
SHA-256 included, and says what it skipped and why (so a damaged newest checkpoint falls back to the one
before). :class:`PairedCheckpointCallback` saves at the end of the rollout in which the step count reached
the checkpoint, after SB3 stored that step's transition: a checkpoint at step N holds N transitions.
:func:`attach_replay_buffer` loads the pair's buffer into the resumed model, checked against the model's
agent count, spaces and step count, at the configured capacity. Folders of older versions (no manifest)
pair by file name and are checked when loaded.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import CheckpointCallback

from .common.model_files import ModelFileError, ReplayBufferFileError, atomic_file, check_model_file

__all__ = [
    "FINAL_BUFFER",
    "MANIFEST_SUFFIX",
    "CheckpointError",
    "Pair",
    "PairedCheckpointCallback",
    "attach_replay_buffer",
    "manifest_path",
    "newest_complete_pair",
    "read_pair",
    "replay_buffer_path",
    "save_pair",
]

MANIFEST_SUFFIX = ".manifest.json"
#: The replay buffer of a run's final model (rl_zoo3's name).
FINAL_BUFFER = "replay_buffer.pkl"
_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")
_CHUNK = 1 << 20


class CheckpointError(ValueError):
    """A checkpoint that is incomplete or inconsistent (message names the file and what is wrong)."""


@dataclass(frozen=True)
class Pair:
    """A model file and the replay buffer saved with it (None when it has none).

    :ivar num_timesteps: the model's step count recorded in the manifest (None without a manifest).
    :ivar manifest: the manifest file (None for a checkpoint of an older version).
    :ivar attachments: the other files the manifest lists, by role (see :func:`save_pair`).
    """

    model: Path
    replay_buffer: Path | None
    num_timesteps: int | None
    manifest: Path | None
    attachments: dict[str, Path] = field(default_factory=dict)


def manifest_path(model_path: str | os.PathLike[str]) -> Path:
    """``<folder>/<stem>.manifest.json`` of a model ``<folder>/<stem>.zip``."""
    path = Path(model_path)
    return path.with_name(path.stem + MANIFEST_SUFFIX)


def replay_buffer_path(model_path: str | os.PathLike[str]) -> Path:
    """Where the replay buffer of a model is saved: ``<prefix>_replay_buffer_<N>_steps.pkl`` beside a
    checkpoint ``<prefix>_<N>_steps.zip`` (SB3's ``CheckpointCallback`` names), else ``replay_buffer.pkl``."""
    path = Path(model_path)
    match = _CHECKPOINT.match(path.name)
    if match:
        return path.with_name(f"{match['prefix']}_replay_buffer_{match['steps']}_steps.pkl")
    return path.with_name(FINAL_BUFFER)


def _entry(path: Path) -> dict[str, Any]:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
    return {"name": path.name, "bytes": path.stat().st_size, "sha256": digest.hexdigest()}


def save_pair(
    model: BaseAlgorithm,
    model_path: str | os.PathLike[str],
    with_replay_buffer: bool,
    attachments: Mapping[str, Path] | None = None,
) -> Pair:
    """Save ``model`` (and its replay buffer) as one checkpoint: buffer, model, then the manifest.

    :param model: the algorithm.
    :param model_path: the model file (``.zip``).
    :param with_replay_buffer: also save the replay buffer (when the model has one).
    :param attachments: role -> a file the caller has already written (atomically) beside the model; the
        manifest lists it like the model and the buffer, so :func:`read_pair` checks it too.
    """
    path = Path(model_path)
    buffer = replay_buffer_path(path)
    has_buffer = with_replay_buffer and getattr(model, "replay_buffer", None) is not None
    if has_buffer:
        model.save_replay_buffer(buffer)  # type: ignore[attr-defined]
    model.save(path)
    files = {"model": _entry(path)}
    if has_buffer:
        files["replay_buffer"] = _entry(buffer)
    extra = dict(attachments or {})
    for role, attachment in extra.items():
        if role in ("model", "replay_buffer") or attachment.parent != path.parent:
            raise ValueError(f"attachment {role!r}: {attachment} must be a file beside {path} with a role of its own")
        files[role] = _entry(attachment)
    record = {"format": 1, "algorithm": type(model).__name__, "num_timesteps": model.num_timesteps, "files": files}
    with atomic_file(manifest_path(path)) as handle:
        handle.write(json.dumps(record, indent=2).encode())
    return Pair(path, buffer if has_buffer else None, model.num_timesteps, manifest_path(path), extra)


def _check_entry(folder: Path, role: str, entry: Any, manifest: Path, digest: bool) -> Path:
    if not isinstance(entry, dict) or not isinstance(entry.get("name"), str) or "/" in entry["name"]:
        raise CheckpointError(f"{manifest}: damaged manifest (bad {role} entry {entry!r})")
    path = folder / entry["name"]
    if not path.is_file():
        raise CheckpointError(f"{path}: missing, but {manifest} lists it as the {role} of this checkpoint")
    size = path.stat().st_size
    if size != entry.get("bytes"):
        raise CheckpointError(
            f"{path}: {size} bytes, but {manifest} recorded {entry.get('bytes')} (truncated or replaced)"
        )
    if digest and _entry(path)["sha256"] != entry.get("sha256"):
        raise CheckpointError(f"{path}: its content differs from what {manifest} recorded (SHA-256 mismatch)")
    return path


def _pickle_looks_complete(path: Path) -> bool:
    """A pickle ends with its STOP opcode ``.``; a truncated one (almost always) does not."""
    with open(path, "rb") as handle:
        handle.seek(0, os.SEEK_END)
        if handle.tell() == 0:
            return False
        handle.seek(-1, os.SEEK_END)
        return handle.read(1) == b"."


def read_pair(model_path: str | os.PathLike[str], verify_digest: bool = True) -> Pair:
    """The checkpoint of ``model_path``, checked against its manifest when it has one.

    :param verify_digest: also compare the files' SHA-256 (reads them); sizes are always compared.
    :raises CheckpointError: for a file that is missing, truncated or changed since the checkpoint, and for a
        checkpoint without its manifest in a folder that has manifests (its save was interrupted).
    """
    path = Path(model_path)
    manifest = manifest_path(path)
    if not manifest.is_file():
        if any(path.parent.glob(f"*{MANIFEST_SUFFIX}")):
            raise CheckpointError(
                f"{path}: no manifest {manifest.name}, but this folder's checkpoints have one: its save was "
                "interrupted before the manifest (the commit record) was written, so it is not a complete checkpoint"
            )
        buffer = replay_buffer_path(path)  # an older version's checkpoint: pair by file name
        return Pair(path, buffer if buffer.is_file() else None, None, None)
    try:
        record = json.loads(manifest.read_text())
        files, steps = record["files"], record["num_timesteps"]
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise CheckpointError(f"{manifest}: damaged manifest ({type(error).__name__}: {error})") from error
    model = _check_entry(path.parent, "model", files.get("model"), manifest, verify_digest)
    if model != path:
        raise CheckpointError(f"{manifest}: lists model {model.name}, not {path.name}")
    buffer = files.get("replay_buffer")
    buffer_file = (
        None if buffer is None else _check_entry(path.parent, "replay buffer", buffer, manifest, verify_digest)
    )
    attachments = {
        role: _check_entry(path.parent, role, entry, manifest, verify_digest)
        for role, entry in files.items()
        if role not in ("model", "replay_buffer")
    }
    return Pair(path, buffer_file, int(steps), manifest, attachments)


def _model_steps(path: Path) -> int:
    """The ``num_timesteps`` stored in a model archive (for ordering the checkpoints of a folder)."""
    with zipfile.ZipFile(path) as archive:
        return int(json.loads(archive.read("data"))["num_timesteps"])


def newest_complete_pair(folder: str | os.PathLike[str], need_replay_buffer: bool = True) -> tuple[Pair, list[str]]:
    """The newest checkpoint of a run folder whose files are complete (model, and buffer if needed).

    :param folder: a run folder (``logs/<algo>/<env>_<N>``).
    :param need_replay_buffer: whether a checkpoint without its replay buffer counts as incomplete.
    :return: the pair and, for each newer checkpoint skipped, why.
    :raises CheckpointError: when the folder has no complete checkpoint.
    """
    root = Path(folder)
    if not root.is_dir():
        raise CheckpointError(f"{root}: not a folder")
    candidates: list[tuple[int, bool, Path]] = []
    skipped: list[str] = []
    for path in sorted(root.glob("*.zip")):
        try:
            check_model_file(path)
            candidates.append((_model_steps(path), manifest_path(path).is_file(), path))
        except (ModelFileError, KeyError, ValueError, TypeError) as error:
            skipped.append(f"{path.name}: {error}")
    for _, _, path in sorted(candidates, key=lambda item: (item[0], item[1]), reverse=True):
        try:
            pair = read_pair(path, verify_digest=True)
        except CheckpointError as error:
            skipped.append(str(error))
            continue
        if need_replay_buffer and pair.replay_buffer is None:
            skipped.append(f"{path.name}: no replay buffer saved with it")
        elif need_replay_buffer and pair.manifest is None and not _pickle_looks_complete(pair.replay_buffer):  # type: ignore[arg-type]
            skipped.append(f"{pair.replay_buffer}: truncated replay buffer (no pickle STOP at its end)")
        else:
            return pair, skipped
    what = "model and replay buffer" if need_replay_buffer else "model"
    raise CheckpointError(f"{root}: no complete checkpoint ({what}); " + "; ".join(skipped or ["no .zip model"]))


def _steps_mismatch(model: Any, buffer: Any) -> str | None:
    """Why ``buffer`` was not saved with ``model`` (by step count), or None."""
    saved = getattr(buffer, "saved_at_timesteps", None)
    if saved is not None:
        if saved != model.num_timesteps:
            return f"it was saved at step {saved}, the model at step {model.num_timesteps}"
        return None
    if buffer.full:  # an older version's buffer: only a filling one can be checked by its count
        return None
    stored = buffer.pos * buffer.n_envs  # older checkpoints were taken before the step's own transitions
    if not model.num_timesteps - buffer.n_envs <= stored <= model.num_timesteps:
        return f"it holds {stored} transitions, the model was saved at step {model.num_timesteps}"
    return None


def attach_replay_buffer(model: Any, pair: Pair, allow_missing: bool = False, truncate_last_traj: bool = True) -> bool:
    """Load the replay buffer of ``pair`` into ``model`` (a resumed model), checked, at ``model.buffer_size``.

    :param allow_missing: with a missing or mismatched buffer, warn and keep the model's empty buffer
        instead of raising (``--resume-without-buffer``).
    :return: whether a buffer was loaded.
    :raises CheckpointError: for a missing or mismatched buffer (unless ``allow_missing``).
    """
    hint = "pass --resume-without-buffer to continue from this model with an empty replay buffer"
    try:
        if pair.replay_buffer is None:
            raise CheckpointError(
                f"{pair.model}: no replay buffer was saved with this model (expected {replay_buffer_path(pair.model)}"
                f"); resume from a checkpoint saved with --save-replay-buffer, or {hint}"
            )
        empty = model.replay_buffer
        try:
            model.load_replay_buffer(pair.replay_buffer, truncate_last_traj=truncate_last_traj)
        except ReplayBufferFileError as error:
            raise CheckpointError(f"{error}; {hint}") from error
        mismatch = _steps_mismatch(model, model.replay_buffer)
        if mismatch is not None:
            model.replay_buffer = empty
            raise CheckpointError(f"{pair.replay_buffer}: not the replay buffer of {pair.model}: {mismatch}; {hint}")
        capacity = getattr(model, "buffer_size", None)
        if capacity is not None and capacity != model.replay_buffer.buffer_size:
            if not hasattr(model.replay_buffer, "with_capacity"):
                held = model.replay_buffer.buffer_size
                raise CheckpointError(
                    f"{pair.replay_buffer}: holds {held} slots, the model's buffer_size is {capacity}; {hint}"
                )
            try:
                model.replay_buffer = model.replay_buffer.with_capacity(capacity)
            except ValueError as error:
                model.replay_buffer = empty
                raise CheckpointError(f"{pair.replay_buffer}: {error}; {hint}") from error
    except CheckpointError as error:
        if not allow_missing:
            raise
        print(f"Warning: {error}. Continuing with an empty replay buffer (--resume-without-buffer).")
        return False
    print(
        f"Resuming from {pair.model} (step {model.num_timesteps}) with its replay buffer {pair.replay_buffer} "
        f"({model.replay_buffer.size()} transitions, capacity {model.replay_buffer.buffer_size})"
    )
    return True


class PairedCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same arguments and file names), writing each checkpoint with
    :func:`save_pair`: buffer, model and manifest, each atomically.

    SB3 calls ``on_step`` after a step and before it stores that step's transition; the checkpoint is taken
    at the end of that rollout instead (with ``train_freq=1``, right after the transition is stored, before
    the gradient step), so that a checkpoint at step N holds all N transitions.
    """

    _due = False

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            self._due = True
        return True

    def _on_rollout_end(self) -> None:
        if self._due:
            self._due = False
            vec_normalize = self.model.get_vec_normalize_env()
            if self.save_vecnormalize and vec_normalize is not None:
                vec_normalize.save(self._checkpoint_path("vecnormalize_", extension="pkl"))
            pair = save_pair(self.model, self._checkpoint_path(extension="zip"), self.save_replay_buffer)
            if self.verbose >= 2:
                print(f"Saving checkpoint {pair.model} (replay buffer: {pair.replay_buffer})")
