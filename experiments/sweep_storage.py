"""The sweep's Tune storage: restored only when this user wrote it, and a source of finished results.

**Ownership.** ``Tuner.restore`` unpickles ``<storage>/<experiment>/tuner.pkl`` in the driver: whoever can
write the storage (a shared bucket, an NFS folder) can make the next resume run their code. When the sweep
creates a Tune experiment it writes ``sweep_owner.json`` beside ``tuner.pkl``: an HMAC-SHA256 of
``tuner.pkl`` under a key that only this user holds (:func:`sweep_key`: ``$SB3_HMCD_SWEEP_KEY`` names the
file, default ``~/.config/sb3_hmcd/sweep.key``, created with mode 0600 on first use). Before a restore,
:func:`check_owner` recomputes it and refuses (naming the file and the flag) a ``tuner.pkl`` without a
record, with a record of another key, or changed since it was signed; ``--trust-storage`` skips the check.
Only ``tuner.pkl`` is signed: Tune's ``experiment_state-*.json`` (rewritten every few seconds) and the
trials' checkpoints are not, so the storage must still be writable by you alone (docs/reliability.md).

**Recovery.** Each trial's final checkpoint holds its ``result.json``. :func:`recover_results` copies any
that the results tree lacks (say, the first run could not write ``--results``), checked like every result
file (:mod:`experiments.result_files`).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from experiments.result_files import RESULT, ResultFileError, parse_result, warn
from experiments.result_store import write_result
from experiments.trial import TrialSpec, same_trial

__all__ = ["OWNER_RECORD", "TUNER_STATE", "check_owner", "recover_results", "sign_owner", "sweep_key"]

OWNER_RECORD = "sweep_owner.json"
#: Tune's pickled Tuner, read by ``Tuner.restore``.
TUNER_STATE = "tuner.pkl"
KEY_VARIABLE = "SB3_HMCD_SWEEP_KEY"
TRUST_FLAG = "--trust-storage"


def sweep_key() -> bytes:
    """This user's signing key (32 random bytes), created with mode 0600 when missing."""
    path = Path(os.environ.get(KEY_VARIABLE) or Path.home() / ".config" / "sb3_hmcd" / "sweep.key")
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:  # another sweep created it just now
            return path.read_bytes()
        with os.fdopen(handle, "wb") as stream:
            stream.write(secrets.token_bytes(32))
    return path.read_bytes()


def _filesystem(path: str) -> tuple[Any, str]:
    """A pyarrow filesystem and the path in it, for a local path or a URI (``s3://``, ``gs://``)."""
    import pyarrow.fs

    if "://" in path:
        filesystem, inner = pyarrow.fs.FileSystem.from_uri(path)
        return filesystem, str(inner)
    return pyarrow.fs.LocalFileSystem(), path


def _read(filesystem: Any, path: str) -> bytes | None:
    if filesystem.get_file_info(path).type.name != "File":
        return None
    with filesystem.open_input_stream(path, compression=None) as stream:  # the bytes, not a gzip file's content
        return bytes(stream.read())


def read_checkpoint_result(filesystem: Any, path: str) -> dict[str, Any]:
    """The checked result file at ``path`` of a (local or remote) filesystem, with its history sidecar read
    from the same folder (:func:`experiments.result_files.parse_result`).

    :raises ResultFileError: naming what is missing or wrong.
    """
    folder = path.rsplit("/", 1)[0]

    def beside(name: str) -> bytes:
        raw = _read(filesystem, f"{folder}/{name}")
        if raw is None:
            raise FileNotFoundError(f"{folder}/{name}")
        return raw

    return parse_result(_read(filesystem, path) or b"", Path(path), beside)


def _signature(data: bytes) -> str:
    return hmac.new(sweep_key(), data, hashlib.sha256).hexdigest()


def sign_owner(experiment_path: str) -> None:
    """Write ``sweep_owner.json`` for the ``tuner.pkl`` Tune has just written at ``experiment_path``."""
    filesystem, root = _filesystem(experiment_path)
    data = _read(filesystem, f"{root}/{TUNER_STATE}")
    if data is None:
        raise FileNotFoundError(f"{experiment_path}/{TUNER_STATE}: Tune wrote no tuner state to sign")
    record = {"format": 1, "signed": TUNER_STATE, "hmac_sha256": _signature(data), "user": _user()}
    with filesystem.open_output_stream(f"{root}/{OWNER_RECORD}") as stream:
        stream.write(json.dumps(record, indent=2).encode())


def _user() -> str:
    try:
        return f"{os.getlogin()}@{os.uname().nodename}"
    except OSError:
        return f"uid {os.getuid()}@{os.uname().nodename}"


def check_owner(experiment_path: str, trust: bool = False) -> None:
    """Refuse to restore a Tune experiment this user did not write (see the module docstring).

    :param experiment_path: ``<storage>/<experiment>``.
    :param trust: skip the check (``--trust-storage``).
    :raises SystemExit: naming the file and what is wrong, and the flag.
    """
    if trust:
        print(f"warning: restoring {experiment_path} without checking who wrote it ({TRUST_FLAG})", flush=True)
        return
    filesystem, root = _filesystem(experiment_path)
    data = _read(filesystem, f"{root}/{TUNER_STATE}")
    record_bytes = _read(filesystem, f"{root}/{OWNER_RECORD}")
    where = f"{experiment_path}/{TUNER_STATE}"
    hint = (
        f"restoring unpickles it, which runs any code it holds. If you trust every writer of this storage, pass "
        f"{TRUST_FLAG}; otherwise remove {experiment_path} or use another --storage"
    )
    if data is None:
        return  # nothing to unpickle; Tune refuses the restore itself
    if record_bytes is None:
        raise SystemExit(f"{where}: no {OWNER_RECORD} beside it (not written by this sweep command); {hint}")
    try:
        record = json.loads(record_bytes)
        signed = str(record["hmac_sha256"])
    except (ValueError, KeyError, TypeError) as error:
        raise SystemExit(f"{experiment_path}/{OWNER_RECORD}: damaged ({error}); {hint}") from error
    if not hmac.compare_digest(signed, _signature(data)):
        raise SystemExit(
            f"{where}: its {OWNER_RECORD} was not signed with your key ({KEY_VARIABLE} or "
            f"~/.config/sb3_hmcd/sweep.key), or the file changed since (recorded user {record.get('user')!r}); {hint}"
        )


def _checkpoint_results(filesystem: Any, root: str) -> list[str]:
    """The ``result.json`` files inside the trials' checkpoint folders under ``root`` (not Tune's own)."""
    import pyarrow.fs

    if filesystem.get_file_info(root).type.name != "Directory":
        return []
    infos = filesystem.get_file_info(pyarrow.fs.FileSelector(root, recursive=True))
    return sorted(
        info.path
        for info in infos
        if info.type.name == "File"
        and info.base_name == RESULT
        and Path(info.path).parent.name.startswith("checkpoint_")
    )


def recover_results(experiment_path: str, results: Path, experiment: str, specs: Sequence[TrialSpec]) -> list[Path]:
    """Copy the finished results held in the Tune experiment's checkpoints that the results tree lacks.

    :param experiment_path: ``<storage>/<experiment>`` (path or URI).
    :param results: root of the result files.
    :param experiment: results folder name.
    :param specs: this sweep's trials (a checkpoint of another trial is left alone).
    :return: the result files written.
    """
    from experiments.sweep_results import result_path, stored_result

    filesystem, root = _filesystem(experiment_path)
    wanted = {json.dumps(asdict(spec), sort_keys=True, default=str): spec for spec in specs}
    written = []
    for path in _checkpoint_results(filesystem, root):
        try:
            result = read_checkpoint_result(filesystem, path)
        except ResultFileError as error:
            warn(error.problems, "not recovered")
            continue
        mine = wanted.get(json.dumps(result["spec"], sort_keys=True, default=str))
        if mine is None or not same_trial(result, mine):
            continue
        target = result_path(results, experiment, mine)
        existing = stored_result(target)
        if existing is not None and same_trial(existing, mine):
            continue
        write_result(target, result)
        print(f"recovered {target} from the Tune checkpoint {path}", flush=True)
        written.append(target)
    return written
