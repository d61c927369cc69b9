"""What the files the experiments write have in common: the code version they record, and how they are written.

:func:`git_commit` is the commit a result, summary or reference file records (``+dirty`` when the code
differs from it; what the sweep and the report write does not count, :data:`GENERATED_PATHS`), and
:func:`write_json_atomically` writes such a file so that it is never half-written.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any

#: Paths whose changes do not make the code version dirty: what the sweep and the report write.
GENERATED_PATHS = ("results", "docs/results.md", "docs/figures")


def git_commit(root: Path | None = None) -> str:
    """The repository's commit (with ``+dirty`` when tracked or new files outside :data:`GENERATED_PATHS`
    differ from it), or ``unknown``.

    :param root: the repository (default: this project's).
    """
    root = root or Path(__file__).resolve().parent.parent
    excluded = [f":(exclude){path}" for path in GENERATED_PATHS]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", ".", *excluded], cwd=root, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def write_json_atomically(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file, fsync and rename (never half-written)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            json.dump(data, stream, separators=(",", ":"), default=str)  # compact: result files are committed
            stream.flush()
            os.fsync(stream.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 would make result files private
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
