"""Model and replay-buffer files that are written atomically and fail with errors naming the file.

:class:`CheckedFiles` is a mixin of every algorithm of this package (through
:class:`~sb3_hmcd.common.run_names.RunNamedAfterClass`). Over Stable-Baselines3's own methods it

- writes ``save`` and ``save_replay_buffer`` files atomically (:func:`atomic_file`: a temporary file in the
  same folder, flushed and fsynced, then renamed over the target), so that a kill leaves either the old
  file or the new one, never a truncated one;
- records the algorithm in the model (``saved_by_algorithm``) and the step count in the buffer
  (``saved_at_timesteps``), so that a file of another algorithm or a buffer of another moment is named
  as such;
- checks a model file before SB3 reads it (a zip archive, CRCs intact, ``data`` and ``policy.pth``
  present, the algorithm that saved it) and turns SB3's errors into :class:`ModelFileError` naming the
  file and what is wrong;
- refuses a replay buffer that is damaged (:class:`ReplayBufferFileError`) or does not fit the model
  (agent count, spaces, number of envs), keeping the model's own buffer.

Loading a model or a replay buffer unpickles data: it can run code. Load only files you trust (as SB3
warns for its own ``load``); see ``docs/reliability.md``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import pathlib
import pickle
import secrets
import zipfile
import zlib
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar, cast

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import GymEnv

__all__ = [
    "CheckedFiles",
    "ModelFileError",
    "ReplayBufferFileError",
    "atomic_file",
    "buffer_mismatches",
    "check_model_file",
    "sb3_read_path",
    "sb3_write_path",
]

SelfCheckedFiles = TypeVar("SelfCheckedFiles", bound="CheckedFiles")


class ModelFileError(ValueError):
    """A model file that is missing, damaged, or not a model of the loading algorithm."""


class ReplayBufferFileError(ValueError):
    """A replay-buffer file that is missing, damaged, or does not fit the model."""


def _fsync_folder(folder: pathlib.Path) -> None:
    with contextlib.suppress(OSError):  # not every platform or filesystem can open a folder
        descriptor = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike[str]) -> Iterator[io.BufferedWriter]:
    """Write ``path`` atomically: yields a binary file in the same folder; on a clean exit it is flushed,
    fsynced and renamed over ``path`` (and the folder fsynced). On an error the temporary file is removed
    and ``path`` is left as it was. The one way this project writes a file that must never be half-written
    (models, replay buffers, checkpoint manifests and states); the file gets the permissions the umask gives.

    :param path: the final file (its folder is created when missing).
    """
    target = pathlib.Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    while True:  # like tempfile.mkstemp, but with the permissions the umask gives (not always 0600)
        temporary = target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp"
        try:
            descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
            break
        except FileExistsError:
            continue
    try:
        with cast(io.BufferedWriter, os.fdopen(descriptor, "wb")) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, target)
        _fsync_folder(target.parent)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise


def sb3_write_path(path: str | os.PathLike[str], suffix: str) -> pathlib.Path:
    """The file SB3 writes for ``path``: ``suffix`` (``"zip"``, ``"pkl"``) is added when it has none."""
    target = pathlib.Path(path)
    return target if target.suffix else pathlib.Path(f"{target}.{suffix}")


def sb3_read_path(path: str | os.PathLike[str], suffix: str) -> pathlib.Path:
    """The file SB3 reads for ``path``: ``path`` itself, else ``path.<suffix>`` when only that exists."""
    target = pathlib.Path(path)
    with_suffix = pathlib.Path(f"{target}.{suffix}")
    return with_suffix if not target.exists() and with_suffix.exists() else target


def check_model_file(path: str | os.PathLike[str], cls: type[BaseAlgorithm] | None = None) -> pathlib.Path:
    """Check that ``path`` (or ``path.zip``) is an intact SB3 model archive, saved by ``cls`` if given.

    :return: the file SB3 would read.
    :raises ModelFileError: naming the file and what is wrong with it.
    """
    target = sb3_read_path(path, "zip")
    if not target.is_file():
        raise ModelFileError(f"{target}: no such model file")
    if target.stat().st_size == 0:
        raise ModelFileError(f"{target}: the model file is empty (0 bytes)")
    if not zipfile.is_zipfile(target):
        raise ModelFileError(f"{target}: not a zip archive (truncated, damaged, or not an SB3 model)")
    try:
        with zipfile.ZipFile(target) as archive:
            names = archive.namelist()
            damaged = archive.testzip()
            raw = archive.read("data") if "data" in names else None
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError) as error:
        raise ModelFileError(f"{target}: damaged zip archive ({error})") from error
    if damaged is not None:
        raise ModelFileError(f"{target}: member {damaged!r} of the archive is damaged (CRC mismatch)")
    if raw is None:
        raise ModelFileError(f"{target}: the archive has no 'data' entry (the model's parameters); not an SB3 model")
    if "policy.pth" not in names:
        raise ModelFileError(f"{target}: the archive has no 'policy.pth' (the policy weights)")
    try:
        data = json.loads(raw)
    except ValueError as error:
        raise ModelFileError(f"{target}: its 'data' entry is not valid JSON ({error})") from error
    saved_by = data.get("saved_by_algorithm") if isinstance(data, dict) else None
    if cls is not None and isinstance(saved_by, str) and saved_by not in {c.__name__ for c in cls.__mro__}:
        raise ModelFileError(f"{target}: saved by {saved_by}, not {cls.__name__}; load it with {saved_by}.load")
    return target


def _reason(error: BaseException) -> str:
    if isinstance(error, KeyError):
        return (
            f"the file has no {error.args[0]!r} state that this algorithm needs "
            "(saved by another algorithm or an older version, or damaged)"
        )
    return f"{type(error).__name__}: {error}"


def _space_text(space: Any) -> str:
    shape = getattr(space, "shape", None)
    return f"{type(space).__name__}{tuple(shape) if shape is not None else ''}"


def buffer_mismatches(model: Any, buffer: Any) -> list[str]:
    """What does not fit between ``model`` and a replay buffer: empty when the buffer can be used."""
    if not isinstance(buffer, ReplayBuffer):
        return [f"it holds a {type(buffer).__name__}, not a replay buffer"]
    problems = []
    model_agents, buffer_agents = getattr(model, "n_agents", None), getattr(buffer, "n_agents", None)
    if model_agents is not None and buffer_agents is not None and model_agents != buffer_agents:
        problems.append(f"it holds {buffer_agents} agents' rewards, the model has {model_agents} agents")
    for name in ("observation_space", "action_space"):
        ours, theirs = getattr(model, name, None), getattr(buffer, name, None)
        if ours is not None and theirs is not None and ours != theirs:
            problems.append(f"its {name} is {_space_text(theirs)}, the model's {_space_text(ours)}")
    if getattr(model, "n_envs", None) not in (None, buffer.n_envs):
        problems.append(f"it was filled by {buffer.n_envs} envs, the model runs {model.n_envs}")
    return problems


class CheckedFiles(BaseAlgorithm):
    """Mixin for a Stable-Baselines3 algorithm (before it among the bases): atomic saves, checked loads.

    See the module docstring. File objects (instead of paths) are passed to SB3 unchanged (and unchecked).
    """

    saved_by_algorithm: str

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """SB3's ``save``, written atomically and recording the algorithm's name."""
        self.saved_by_algorithm = type(self).__name__
        if not isinstance(path, (str, os.PathLike)):
            super().save(path, exclude=exclude, include=include)
            return
        with atomic_file(sb3_write_path(path, "zip")) as handle:
            super().save(handle, exclude=exclude, include=include)

    @classmethod
    def load(
        cls: type[SelfCheckedFiles],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfCheckedFiles:
        """SB3's ``load`` after :func:`check_model_file`; its errors become :class:`ModelFileError`.

        Loading unpickles data from the file: load only models you trust.
        """
        options: dict[str, Any] = dict(
            env=env, device=device, custom_objects=custom_objects, print_system_info=print_system_info
        )
        if not isinstance(path, (str, os.PathLike)):
            return super().load(path, force_reset=force_reset, **options, **kwargs)
        target = check_model_file(path, cls)
        try:
            return super().load(target, force_reset=force_reset, **options, **kwargs)
        except Exception as error:
            raise ModelFileError(f"{target}: cannot be loaded as {cls.__name__}: {_reason(error)}") from error

    def save_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase) -> None:
        """SB3's ``save_replay_buffer``, written atomically and recording the step count in the buffer."""
        buffer = getattr(self, "replay_buffer", None)
        if buffer is not None:
            buffer.saved_at_timesteps = self.num_timesteps
        if not isinstance(path, (str, os.PathLike)):
            super().save_replay_buffer(path)  # type: ignore[misc]
            return
        with atomic_file(sb3_write_path(path, "pkl")) as handle:
            super().save_replay_buffer(handle)  # type: ignore[misc]

    def load_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        """SB3's ``load_replay_buffer``, refusing a damaged file or a buffer that does not fit this model
        (:class:`ReplayBufferFileError`; the model keeps its own buffer then). Unpickles: trusted files only."""
        previous = getattr(self, "replay_buffer", None)
        target: Any = path
        if isinstance(path, (str, os.PathLike)):
            target = sb3_read_path(path, "pkl")
            if not target.is_file():
                raise ReplayBufferFileError(f"{target}: no such replay buffer file")
        try:
            super().load_replay_buffer(target, truncate_last_traj=truncate_last_traj)  # type: ignore[misc]
        except (pickle.UnpicklingError, EOFError, AssertionError, AttributeError, ImportError, ValueError) as error:
            self.replay_buffer = previous
            raise ReplayBufferFileError(f"{target}: damaged or not a replay buffer ({_reason(error)})") from error
        problems = buffer_mismatches(self, self.replay_buffer)
        if problems:
            self.replay_buffer = previous
            raise ReplayBufferFileError(f"{target}: the replay buffer does not fit this model: {'; '.join(problems)}")
