"""Run the training launcher with a fault injected: killed (SIGKILL) while it writes a given file.

``python tests/kill_while_writing.py GLOB ARGS...`` runs ``python -m sb3_hmcd.train ARGS...`` with
:func:`~sb3_hmcd.common.model_files.atomic_file` monkeypatched (:func:`kill_while_writing`): when the file
being written has a name matching ``GLOB``, the process cuts the temporary file to half its size and kills
itself before the rename, as a power cut in the middle of a write would. The library has no such hook.
"""

from __future__ import annotations

import contextlib
import fnmatch
import io
import os
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from sb3_hmcd import checkpoints, train
from sb3_hmcd.common import model_files


def kill_while_writing(monkeypatch: pytest.MonkeyPatch, pattern: str) -> None:
    """Make every :func:`~sb3_hmcd.common.model_files.atomic_file` of a file named like ``pattern`` end in a
    SIGKILL of this process, the temporary file half written, before it would be renamed into place."""
    real = model_files.atomic_file

    @contextlib.contextmanager
    def killed_while_writing(path: str | os.PathLike[str]) -> Iterator[io.BufferedWriter]:
        with real(path) as handle:
            yield handle
            if fnmatch.fnmatch(Path(path).name, pattern):
                handle.flush()
                handle.truncate(handle.tell() // 2)
                handle.flush()
                os.fsync(handle.fileno())
                os.kill(os.getpid(), signal.SIGKILL)

    monkeypatch.setattr(model_files, "atomic_file", killed_while_writing)
    monkeypatch.setattr(checkpoints, "atomic_file", killed_while_writing)


if __name__ == "__main__":
    with pytest.MonkeyPatch.context() as patch:
        kill_while_writing(patch, sys.argv[1])
        train.main(sys.argv[2:])
